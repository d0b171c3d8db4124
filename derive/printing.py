"""SymPy printers for the two backends: integer and half-integer powers become multiplications and
sqrt, rationals become float divisions, pi a named constant."""

from __future__ import annotations

import re

from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter

__all__ = ["CPrinter", "LaneCPrinter", "NumpyPrinter"]


def _pow_parts(printer, expr):
    """Print ``b**e`` for small integer and half-integer ``e`` without pow(); None otherwise."""
    base, exp = expr.base, expr.exp
    if not exp.is_Rational:
        return None
    num, den = int(exp.p), int(exp.q)
    if den not in (1, 2) or abs(num) > 8:
        return None
    b = printer.parenthesize(base, 1000)  # always parenthesise the base
    k, half = (abs(num), False) if den == 1 else (abs(num) // 2, True)
    factors = [b] * k + ([printer._sqrt(printer._print(base))] if half else [])
    body = "*".join(factors)
    if num > 0:
        return body if len(factors) == 1 else f"({body})"
    return f"{printer._one}/({body})"


class CPrinter(C99CodePrinter):
    _one = "1.0"

    def __init__(self):
        super().__init__({"math_macros": {}})

    def _sqrt(self, s):
        return f"sqrt({s})"

    def _print_Pow(self, expr):
        out = _pow_parts(self, expr)
        return out if out is not None else super()._print_Pow(expr)

    def _print_Rational(self, expr):
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Pi(self, expr):
        return "SLUNGLOAD_PI"


class LaneCPrinter(CPrinter):
    """The C printer of the batch kernels that evaluate SLUNGLOAD_LANES points at once: every value is
    a vector over the lanes (GCC/Clang vector extensions, ``slungload_v4d``), so the arithmetic
    operators act lane by lane and the math functions are the ``slungload_v_*`` helpers of the
    template (``slungload_v_sqrt`` is the vector square root; the others call libm per lane)."""

    _functions = re.compile(r"\b(sqrt|acos|asin|atan2|atan|cos|sin|tan|exp|log|pow|fabs)\(")

    def doprint(self, expr, assign_to=None):
        code = super().doprint(expr, assign_to)
        if not getattr(expr, "free_symbols", None):  # a constant: the scalar code, in every lane
            return f"((slungload_v4d){{{code}, {code}, {code}, {code}}})"
        return self._functions.sub(r"slungload_v_\1(", code)


class NumpyPrinter(NumPyPrinter):
    _one = "1.0"

    def __init__(self):
        super().__init__({"fully_qualified_modules": False, "inline": True})

    def _sqrt(self, s):
        return f"sqrt({s})"

    def _print_Pow(self, expr, rational=False):
        out = _pow_parts(self, expr)
        return out if out is not None else super()._print_Pow(expr, rational=rational)

    def _print_Rational(self, expr):
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Pi(self, expr):
        return "pi"


