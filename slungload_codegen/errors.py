"""Exception classes of slungload_codegen.

Every class subclasses the built-in exception that fits, so ``except ValueError``
keeps working; each message names the argument and the problem.
"""

from __future__ import annotations

__all__ = [
    "SlungloadError",
    "ShapeError",
    "DTypeError",
    "NonFiniteError",
    "ParameterError",
    "DomainError",
    "SingularTransformError",
    "AttitudeLawError",
    "CompilerError",
    "UnsafeFolderError",
]


class SlungloadError(Exception):
    """Base class of every error this package raises on purpose."""


class ShapeError(SlungloadError, ValueError):
    """An array has the wrong shape, e.g. "z is expected to have shape (..., 18); got (17,)"."""


class DTypeError(SlungloadError, TypeError):
    """An array is not real-valued numbers, e.g. "u must be real numbers; got dtype complex128"."""


class NonFiniteError(SlungloadError, ValueError):
    """An input holds NaN or ±inf, e.g. "z holds a non-finite value (nan) at index (3,)"."""


class ParameterError(SlungloadError, ValueError):
    """A physical parameter or gain violates its constraint, e.g. "w1 + w2 must be 1; got 1.1"."""


class DomainError(SlungloadError, ValueError):
    """A state is off the constraint manifold or outside the controller domain Z̃ (SPEC §2, §4).

    e.g. "z is outside the domain: theta = 0.81 rad is outside (0, pi/4)".
    """


class SingularTransformError(DomainError):
    """ū could not be computed: B_R is numerically rank-deficient or not finite (outside Z̃)."""


class AttitudeLawError(DomainError):
    """The attitude law of SPEC §8 is undefined: r_i·n_i <= 0 or |u_cl,i| = 0."""


class CompilerError(SlungloadError, RuntimeError):
    """The C backend could not be built, e.g. no C compiler is installed."""


class UnsafeFolderError(CompilerError):
    """A folder meant for compiled code is not private (another user's, writable by others, a link):
    nothing is compiled into it or loaded from it."""
