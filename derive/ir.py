"""The IR's types: a kernel (:class:`KernelSpec`) and its outputs (:class:`Output`).

A :class:`KernelSpec` names a kernel, documents it (with the SPEC/paper equation), lists its array
inputs (:class:`~derive.symbols.Arg`, each entry documented) and its outputs (:class:`Output`,
row-major flattened SymPy expressions).  *Composite* kernels (ū with its rank check, u_cl, the
attitude law) are not one expression: they chain other kernels, written once per backend in
runtime/; their layout is still declared here.  :mod:`derive.kernels` lists every kernel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

__all__ = ["Output", "KernelSpec", "COMPOSITES"]

# where the composite kernels' bodies are written by hand (runtime/c/composites.c for C,
# runtime/numpy/slungload_runtime.py for NumPy)
COMPOSITES = "runtime/c/composites.c, runtime/numpy/slungload_runtime.py"


@dataclass(frozen=True)
class Output:
    """One output array of a kernel: ``exprs`` is its row-major flattening, ``shape`` its shape."""

    name: str
    shape: tuple
    exprs: tuple
    doc: str

    @staticmethod
    def of(name: str, value, doc: str) -> "Output":
        if isinstance(value, sp.MatrixBase):
            shape = (value.rows,) if value.cols == 1 else (value.rows, value.cols)
            exprs = tuple(value)  # row-major
        else:
            shape, exprs = (), (sp.sympify(value),)
        return Output(name, shape, exprs, doc)

    @property
    def size(self) -> int:
        n = 1
        for s in self.shape:
            n *= s
        return n


@dataclass(frozen=True)
class KernelSpec:
    """A kernel: name, documentation, inputs, outputs (see module docstring)."""

    name: str
    summary: str
    equation: str
    inputs: tuple
    outputs: tuple
    composite: bool = False
    uses: tuple = field(default=())  # composite kernels: the kernels they chain ...
    solve: str = ""  # ... the solve they end with ...
    runtime: str = ""  # ... and the hand-written file (per backend, runtime/<c|numpy>/...) with their body
    notes: str = ""
    # "z_domain": z must lie in Z~ (SPEC §4); "x_domain": |n| = 1, theta in (0, pi) (X~, SPEC §6);
    # "x_law_domain": also theta < pi/4, where the cable-angle law's barrier lives (SPEC §7)
    requires: str = ""
    definitions: tuple = field(default=())  # named intermediates (symbol, expr) the outputs may use
    cse: str | None = "basic"  # sympy.cse optimizations
    intermediates: tuple = field(default=())  # (symbol, expr) computed inside the kernel, CSE'd with the outputs
    tangent_of: str = ""  # forward-mode kernel: the primal kernel it differentiates ...
    tangent_map: tuple = field(default=())  # ... and ((primal input, its rate input), ...)
    tangent_outputs: tuple = field(default=())  # ... and the primal outputs whose rates it returns (all if empty)
    # the batches' AVX2 path (SLUNGLOAD_LANES points at a time): generated for expression kernels unless
    # False; composites have one only where a hand-written ..._lanes body exists (True)
    lanes: bool | None = None

    @property
    def has_lanes(self) -> bool:
        return bool(self.lanes) if self.composite or self.lanes is not None else True

    def expanded_outputs(self) -> list:
        """Every output entry with the named intermediates substituted: expressions of the inputs only."""
        exprs = [e for o in self.outputs for e in o.exprs]
        for sym, value in reversed(self.intermediates):
            exprs = [e.xreplace({sym: value}) for e in exprs]
        for sym, value in reversed(self.definitions):
            exprs = [e.xreplace({sym: value}) for e in exprs]
        return exprs
