"""Controllers, by interface: what a controller declares, and a wrapper for yours.

A controller is any object with

``state_width``
    the width of the state it takes: 18 (``z``) or 24 (``zbar = (z, r1, r2)``, SPEC §8);
``output``
    what it returns: ``"force"`` (``u = (u1, u2)``, 6, the fully actuated model) or
    ``"attitude"`` (``v = (U1, U2, ω_r1, ω_r2)``, 8, vehicles that push along ``r_i``);
``jet_order``
    the highest derivative of the reference trajectory it reads (``None``: it reads none);
``c_stepper``
    the generated C stepper that runs it (``"fully_actuated"``, ``"attitude"``) or ``None``
    (the Python loop over the kernels runs it);
``__call__(t, z)``
    its output at time ``t`` and state ``z``;
``stateful``, ``reset()`` (optional)
    a controller that keeps a state between samples (the rejecting laws' disturbance estimate) says
    ``stateful = True``: it runs sampled-data control only, and ``reset()`` starts each run afresh.

:func:`slungload_codegen.simulate`, :func:`~slungload_codegen.simulate_batch`, the sweeps and the
plants dispatch on these declarations (:func:`describe` checks them), never on a class.  The
paper's laws (:mod:`.laws`: ``PaperController``, ``AttitudeController``) declare a C stepper; any other
object with the interface, or a plain callable wrapped by :func:`controller`, runs in the Python
loop with the same projection, domain and tension checks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, runtime_checkable

import numpy as np

from ..errors import DTypeError, ParameterError, ShapeError
from ..layout import GAINS, ZBAR, U, V, Z

OFF_MANIFOLD = ("refuse", "project")
OUTPUTS = {"force": (Z.size, U.size), "attitude": (ZBAR.size, V.size)}  # output: (state width, output width)
C_STEPPERS = {"fully_actuated": "force", "attitude": "attitude"}  # C stepper: the output it integrates

__all__ = ["Controller", "FunctionController", "controller", "describe", "ControllerSpec",
           "off_manifold_policy", "controller_output", "OFF_MANIFOLD", "OUTPUTS", "C_STEPPERS"]


@runtime_checkable
class Controller(Protocol):
    """The interface :func:`slungload_codegen.simulate` runs (see the module docstring)."""

    state_width: int
    output: str

    def __call__(self, t, z): ...


@dataclass(frozen=True)
class ControllerSpec:
    """A controller's checked declaration: everything the loops, the plants and the tools use of
    it.  :func:`describe` is the one place that reads a controller's attributes.

    ``jets(t)`` is its trajectory's jets at an array of times (None: it reads no trajectory);
    ``fast(t, z)`` and ``fast_jets(jets_row, z)`` are its unchecked paths (the paper's laws);
    ``kernels``, ``P`` and ``G`` are the kernels, the model's parameters and the gains it computes
    with (None where it declares none); ``off_manifold`` is its policy for measured states off the
    manifold (:func:`off_manifold_policy`); ``trajectory``, ``params`` and ``gains`` are what a result
    folder records of it (its desired trajectory, ``Params``, ``Gains``; None where it has none)."""

    state_width: int
    output: str
    output_width: int
    jet_order: int | None
    c_stepper: str | None
    off_manifold: str = "refuse"
    # what it computes with (not part of a declaration's equality or repr)
    jets: Callable | None = field(default=None, compare=False, repr=False)
    fast: Callable | None = field(default=None, compare=False, repr=False)
    fast_jets: Callable | None = field(default=None, compare=False, repr=False)
    kernels: object = field(default=None, compare=False, repr=False)
    P: np.ndarray | None = field(default=None, compare=False, repr=False)
    G: np.ndarray | None = field(default=None, compare=False, repr=False)
    # what a result folder records of it: the trajectory it follows, its Params and Gains (None: none)
    trajectory: object = field(default=None, compare=False, repr=False)
    params: object = field(default=None, compare=False, repr=False)
    gains: object = field(default=None, compare=False, repr=False)
    stateful: bool = False
    reset: Callable | None = field(default=None, compare=False, repr=False)
    # a rejecting law's estimator ("observer", "integral"), its gains and its model of the thrust limit
    rejection: str | None = None
    rejection_gains: object = field(default=None, compare=False, repr=False)
    thrust_limit: object = field(default=None, compare=False, repr=False)

    def begin_run(self, sampled: bool) -> None:
        """A run starts: a stateful controller needs sampled-data control, and is reset."""
        if not self.stateful:
            return
        if not sampled:
            raise ParameterError("this controller is stateful (a disturbance estimate that steps once per sample): "
                                 "it runs sampled-data control only; give control_rate (Hz), e.g. control_rate=100")
        if self.reset is not None:
            self.reset()

    @property
    def attitude_gain(self) -> float:
        """k_r of the gains (the rigid vehicles' inner loop uses it), 0 for a law without gains."""
        return float(self.G[GAINS.k_r]) if self.G is not None else 0.0

    def law(self, ctrl, jets: np.ndarray | None = None) -> Callable:
        """``law(t, z, row) -> record`` of ``ctrl``: its output first, then (attitude laws) the
        fully actuated law ``u_cl`` and the directions ``r*`` it follows (NaN for a law that has
        none).  The paper's laws read row ``row`` of the precomputed half-step ``jets`` (the rows
        the C stepper reads).  Any other controller gets a copy of the state (writing into its
        argument cannot change the run) and its output is checked and copied
        (:func:`controller_output`)."""
        attitude = self.output == "attitude"
        if jets is not None and self.fast_jets is not None:
            fast_jets = self.fast_jets
            if attitude:
                return lambda t, z, row: fast_jets(jets[row], z)
            return lambda t, z, row: (fast_jets(jets[row], z),)
        if self.fast is not None:
            fast = self.fast
            if attitude:
                return lambda t, z, row: fast(t, z)
            return lambda t, z, row: (fast(t, z),)
        width = self.output_width
        unknown = (np.full(U.size, np.nan), np.full(U.size, np.nan)) if attitude else ()

        def law(t, z, row):
            return (controller_output(ctrl(t, z.copy()), ctrl, t, width, self.output), *unknown)

        return law


def controller_output(out, ctrl, t: float, width: int, output: str) -> np.ndarray:
    """A foreign controller's output at time ``t`` as a fresh float64 array of shape (width,):
    :class:`DTypeError` for anything but real numbers (a string, a dict, complex numbers: the
    imaginary part is never dropped), :class:`ShapeError` for another shape.  Non-finite values
    pass: the loop ends the run on them with status ``non_finite``."""
    what = f"the controller {ctrl!r} returned"
    try:
        arr = np.array(out, copy=True)
    except (ValueError, TypeError) as exc:
        raise ShapeError(f"{what} an array that is not rectangular at t = {t:g} s ({exc})") from None
    if arr.dtype.kind == "O" and arr.ndim and all(isinstance(v, (int, float, np.integer, np.floating))
                                                  and not isinstance(v, (bool, np.bool_)) for v in arr.flat):
        arr = arr.astype(np.float64)
    if arr.dtype.kind not in "fiu":
        raise DTypeError(f"{what} {type(out).__name__} of dtype {arr.dtype} at t = {t:g} s; its output "
                         f"{output!r} must be ({width},) real numbers")
    if arr.shape != (width,):
        raise ShapeError(f"{what} shape {arr.shape} at t = {t:g} s; its output {output!r} has shape ({width},)")
    return np.ascontiguousarray(arr, dtype=np.float64)


def describe(ctrl) -> ControllerSpec:
    """Check what ``ctrl`` declares and return it; a :class:`ParameterError` names what is missing or wrong.

    A plain function has no declaration: wrap it, ``slc.controller(fn, state_width=18)``.
    """
    missing = [a for a in ("state_width", "output") if not hasattr(ctrl, a)]
    if missing or not callable(ctrl):
        what = "is not callable" if not callable(ctrl) else f"declares no {' and no '.join(missing)}"
        raise ParameterError(f"{type(ctrl).__name__} {what}: a controller is a callable (t, z) -> output that "
                             "declares state_width (18 or 24) and output ('force' or 'attitude'); wrap a plain "
                             "function with slc.controller(fn, state_width=18)")
    output = ctrl.output
    if output not in OUTPUTS:
        raise ParameterError(f"{type(ctrl).__name__}.output must be one of {tuple(OUTPUTS)}; got {output!r}")
    width, out_width = OUTPUTS[output]
    if ctrl.state_width != width:
        raise ParameterError(f"{type(ctrl).__name__}: a controller with output {output!r} takes states of width "
                             f"{width}; it declares state_width = {ctrl.state_width!r}")
    stepper = getattr(ctrl, "c_stepper", None)
    if stepper is not None and C_STEPPERS.get(stepper) != output:
        raise ParameterError(f"{type(ctrl).__name__}.c_stepper must be None or the stepper of its output "
                             f"({[s for s, o in C_STEPPERS.items() if o == output][0]!r}); got {stepper!r}")
    jet_order = getattr(ctrl, "jet_order", None)
    return ControllerSpec(width, output, out_width, jet_order, stepper, off_manifold_policy(ctrl),
                          jets=getattr(ctrl, "jets", None) if jet_order is not None else None,
                          fast=getattr(ctrl, "unchecked", None), fast_jets=getattr(ctrl, "unchecked_jets", None),
                          kernels=getattr(ctrl, "kernels", None), P=getattr(ctrl, "P", None),
                          G=getattr(ctrl, "G", None), trajectory=getattr(ctrl, "trajectory", None),
                          params=getattr(ctrl, "params", None), gains=getattr(ctrl, "gains", None),
                          stateful=bool(getattr(ctrl, "stateful", False)), reset=getattr(ctrl, "reset", None),
                          rejection=getattr(ctrl, "rejection", None),
                          rejection_gains=getattr(ctrl, "rejection_gains", None),
                          thrust_limit=getattr(ctrl, "thrust_limit", None))


class FunctionController:
    """A plain function ``fn(t, z) -> output`` with the declarations a controller needs.

    Made by :func:`controller`.  It runs in the Python loop of :func:`slc.simulate`, which projects
    the state onto the manifold after every step, checks the domain Z̃ and the tensions at every
    sample (a law that makes a cable push ends the run with ``slack_cable``), and checks the
    output's shape and finiteness.
    """

    jet_order = None
    c_stepper = None

    def __init__(self, fn, state_width: int = Z.size, output: str | None = None, name: str | None = None,
                 off_manifold: str = "refuse"):
        if not callable(fn):
            raise ParameterError(f"controller(fn, ...) needs a callable; got {type(fn).__name__}")
        if off_manifold not in OFF_MANIFOLD:
            raise ParameterError(f"off_manifold must be one of {OFF_MANIFOLD}; got {off_manifold!r}")
        self.off_manifold = off_manifold
        if output is None:
            output = next((o for o, (w, _) in OUTPUTS.items() if w == state_width), None)
        self.fn = fn
        self.state_width = state_width
        self.output = output
        self.name = name or getattr(fn, "__name__", type(fn).__name__)
        describe(self)  # a wrong declaration is refused here, not at the first step

    def __call__(self, t, z):
        return self.fn(t, z)

    def __repr__(self):
        return (f"controller({self.name}, state_width={self.state_width}, output={self.output!r}, "
                f"off_manifold={self.off_manifold!r})")


def controller(fn, state_width: int = Z.size, output: str | None = None, name: str | None = None,
               off_manifold: str = "refuse") -> FunctionController:
    """Declare a plain function ``fn(t, z)`` a controller for :func:`slc.simulate`.

    ``state_width`` 18 (default) takes ``z`` and returns forces ``u`` (6); 24 takes
    ``zbar = (z, r1, r2)`` and returns ``v = (U1, U2, ω_r1, ω_r2)`` (8).

    ``off_manifold`` declares what the plant may give ``fn`` when the measured state is off the
    constraint manifold (measurement noise, a slack cable of :class:`slc.MujocoPlant`), as for
    :class:`PaperController`: ``"refuse"`` (default) — such a state never reaches ``fn``: noise is
    refused up front and a MuJoCo run ends at the first one (``left_domain``, with the reason);
    ``"project"`` — ``fn`` gets the measurement projected onto the manifold (:func:`slc.project`).

    Examples
    --------
    >>> import numpy as np, slungload_codegen as slc
    >>> P = slc.Params()
    >>> hover = slc.controller(lambda t, z: np.array([0, 0, 0.5 * P.m * P.g + P.m1 * P.g,
    ...                                               0, 0, 0.5 * P.m * P.g + P.m2 * P.g]))
    >>> slc.simulate(hover, slc.paper_initial_state(P), t_final=0.02, dt=0.01, P=P).status.ok
    True
    """
    return FunctionController(fn, state_width, output, name, off_manifold)


def off_manifold_policy(ctrl) -> str:
    """What ``ctrl`` does with a measured state off the manifold: its declared ``off_manifold``
    (``"refuse"`` or ``"project"``), and ``"refuse"`` for a controller that declares nothing, so
    that no plant changes the state a controller sees without its say.  The one rule for every plant."""
    policy = getattr(ctrl, "off_manifold", "refuse")
    if policy not in OFF_MANIFOLD:
        raise ParameterError(f"{type(ctrl).__name__}.off_manifold must be one of {OFF_MANIFOLD}; got {policy!r}")
    return policy
