"""python-control systems of the model and of a closed loop (the optional ``control`` extra).

>>> import slungload_codegen as slc
>>> from slungload_codegen.interop import control as slctl
>>> plant = slctl.plant(slc.Params())
>>> plant.nstates, plant.ninputs, plant.noutputs
(18, 6, 20)

* :func:`plant` — the model ``ż = Z(z, u)``: states ``z`` (labelled ``p_x … v2_z``), inputs ``u``
  (``u1_x … u2_z``), outputs ``z`` and the tensions ``T1, T2`` (a negative tension is a cable that
  would have to push: the model is bilateral, see ``k.vector_field``).
* :func:`closed_loop` — ``ż = Z(z, u(t, z))`` under a controller: no inputs, outputs ``z``, the
  controller's output and the tensions.

Both work with ``ct.input_output_response``, ``ct.linearize`` (in z: use
:func:`slungload_codegen.linearize` for exact Jacobians and the 14 minimal coordinates) and
``ct.interconnect``.

**The all-zero state.** python-control evaluates a system's update and output functions once at
``x = 0`` when it builds or checks some systems.  For this model that is no state at all (both cables
of length 0, the tensions undefined), so the functions here answer that one probe with zeros of
the right shape; any other state outside the model's domain raises the package's named error.
"""

from __future__ import annotations

import numpy as np

from ..arrays import as_real_array
from ..errors import DomainError, NonFiniteError, ParameterError, ShapeError
from ..kernels.loader import load_kernels
from ..kernels.validate import state_violation
from ..layout import U, Z
from ..params import Params, param_array
from ..sim.control import describe
from ..sim.results import INPUT_LABELS, STATE_LABELS

__all__ = ["plant", "closed_loop", "INTEROP_MANIFOLD_TOL"]


def _control():
    try:
        import control
    except ImportError:
        raise ImportError("slungload_codegen.interop.control needs python-control: "
                          "pip install 'slungload-codegen[control]' (or pip install control)") from None
    return control


# python-control integrates without projecting onto the manifold and ct.linearize perturbs states by
# finite differences, so the adapters accept states this close to it (relative), not MANIFOLD_TOL's 1e-6
INTEROP_MANIFOLD_TOL = 1e-3


def _probe(x) -> bool:
    """python-control's all-zero probe (module docstring)."""
    return not np.any(x)


def _checked(x, u, Pa):
    """The state (and input) as the kernels' checked calls take them: one real, finite state of shape
    (18,) within :data:`INTEROP_MANIFOLD_TOL` of the manifold (a cable twice its length is no state of
    the model), one finite input (6,); a named error otherwise."""
    z = as_real_array(x, "the state x", Z.size)
    if z.shape != (Z.size,):
        raise ShapeError(f"the state x must have shape ({Z.size},); got {z.shape}")
    with np.errstate(all="ignore"):
        message = state_violation(z, Pa, INTEROP_MANIFOLD_TOL, domain=False)
    if message is not None:
        raise DomainError(f"the state x is not a state of the model: {message}")
    if u is None:
        return np.ascontiguousarray(z), None
    uu = as_real_array(u, "the input u", U.size)
    if uu.shape != (U.size,):
        raise ShapeError(f"the input u must have shape ({U.size},); got {uu.shape}")
    return np.ascontiguousarray(z), np.ascontiguousarray(uu)


def plant(P, backend: str = "c", name: str = "slungload"):
    """The model ``ż = Z(z, u)`` as a ``control.NonlinearIOSystem`` (outputs: z, T1, T2)."""
    ct = _control()
    k = load_kernels(backend)
    Pa = np.ascontiguousarray(param_array(P))

    def update(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size)
        return k.vector_field.unchecked(*_checked(x, u, Pa), Pa)

    def output(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size + 2)
        z, uu = _checked(x, u, Pa)
        return np.concatenate([z, k.tensions.unchecked(z, uu, Pa)])

    return ct.NonlinearIOSystem(update, output, states=list(STATE_LABELS), inputs=list(INPUT_LABELS),
                                outputs=list(STATE_LABELS) + ["T1", "T2"], name=name)


def closed_loop(ctrl, P=None, name: str = "slungload_closed_loop"):
    """``ż = Z(z, u(t, z))`` under a force controller, as a ``control.NonlinearIOSystem``.

    No inputs; outputs ``z``, the controller's output ``u`` and the tensions.  The right-hand side
    uses the controller's unchecked path where it has one (the smooth extension of the law, which an
    integrator's intermediate states need, as in ``slc.simulate``'s RK4 stages)."""
    ct = _control()
    spec = describe(ctrl)
    if spec.output != "force":
        raise ParameterError(f"closed_loop takes a force controller (output 'force'); this one's is {spec.output!r}")
    Pa = np.ascontiguousarray(param_array(P if P is not None else spec.P if spec.P is not None else Params()))
    kernels = spec.kernels if spec.kernels is not None else load_kernels("c")
    record = spec.law(ctrl)  # the unchecked path where it has one, else the call with its output checked

    def law(t, z):
        u = record(t, z, None)[0]
        if not np.isfinite(u).all():  # N6: a NaN input made NaN derivatives that the integrator went on with
            raise NonFiniteError(f"the controller {ctrl!r} returned a non-finite input at t = {t:g} s: "
                                 f"{np.asarray(u).tolist()} (the state is outside the law's domain?)")
        return u

    def update(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size)
        z, _ = _checked(x, None, Pa)
        return kernels.vector_field.unchecked(z, law(float(t), z), Pa)

    def output(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size + U.size + 2)
        z, _ = _checked(x, None, Pa)
        uu = law(float(t), z)
        return np.concatenate([z, uu, kernels.tensions.unchecked(z, uu, Pa)])

    return ct.NonlinearIOSystem(update, output, states=list(STATE_LABELS), inputs=0,
                                outputs=list(STATE_LABELS) + list(INPUT_LABELS) + ["T1", "T2"],
                                name=name)
