"""The CasADi backend: every kernel as CasADi expressions, emitted by ``make derive`` from the same
CSE'd forms as the C and NumPy backends (``generated/slungload_casadi.py``; the optional ``casadi``
extra).

>>> from slungload_codegen.interop import casadi as slca
>>> k = slca.kernels()
>>> f = k.functions()["closed_loop_input"]          # a casadi.Function: (z, jets, P, gains) -> u
>>> f.name_in(), f.name_out()
(['z', 'jets', 'P', 'gains'], ['u'])

Build an MPC or an NLP on ``k.vector_field``, ``k.tensions``, ``k.state_transform``,
``k.input_transform``, ``k.closed_loop_input`` (any kernel of the manifest), called on
``casadi.SX``/``MX`` vectors.  The expressions carry no domain check: keep an optimisation's states
in Z~ (SPEC §4; ``slc.check_state`` on its results).
"""

from __future__ import annotations

from functools import cache

__all__ = ["kernels"]


@cache
def _load(where: str):
    import importlib.util
    from pathlib import Path

    try:
        import casadi  # noqa: F401
    except ImportError:
        raise ImportError("the CasADi backend needs CasADi: pip install 'slungload-codegen[casadi]' "
                          "(or pip install casadi)") from None
    spec = importlib.util.spec_from_file_location("slungload_generated_casadi", Path(where) / "slungload_casadi.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def kernels():
    """The generated CasADi module: one function per kernel, ``functions()``, ``SIGNATURES``."""
    from ..artifacts import generated_dir

    return _load(str(generated_dir()))
