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

from ..layout import U, Z
from ..results import INPUT_LABELS, STATE_LABELS

__all__ = ["plant", "closed_loop"]


def _control():
    try:
        import control
    except ImportError:
        raise ImportError("slungload_codegen.interop.control needs python-control: "
                          "pip install 'slungload-codegen[control]' (or pip install control)") from None
    return control


def _probe(x) -> bool:
    """python-control's all-zero probe (module docstring)."""
    return not np.any(x)


def plant(P, backend: str = "c", name: str = "slungload"):
    """The model ``ż = Z(z, u)`` as a ``control.NonlinearIOSystem`` (outputs: z, T1, T2)."""
    from ..kernels import load_kernels
    from ..params import param_array

    ct = _control()
    k = load_kernels(backend)
    Pa = np.ascontiguousarray(param_array(P))

    def update(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size)
        return k.vector_field.unchecked(np.ascontiguousarray(x, float), np.ascontiguousarray(u, float), Pa)

    def output(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size + 2)
        z, uu = np.ascontiguousarray(x, float), np.ascontiguousarray(u, float)
        return np.concatenate([z, k.tensions.unchecked(z, uu, Pa)])

    return ct.NonlinearIOSystem(update, output, states=list(STATE_LABELS), inputs=list(INPUT_LABELS),
                                outputs=list(STATE_LABELS) + ["T1", "T2"], name=name)


def closed_loop(ctrl, P=None, name: str = "slungload_closed_loop"):
    """``ż = Z(z, u(t, z))`` under a force controller, as a ``control.NonlinearIOSystem``.

    No inputs; outputs ``z``, the controller's output ``u`` and the tensions.  The right-hand side
    uses the controller's unchecked path where it has one (the smooth extension of the law, which an
    integrator's intermediate states need, as in ``slc.simulate``'s RK4 stages)."""
    from ..control import describe
    from ..errors import ParameterError
    from ..params import Params, param_array

    ct = _control()
    spec = describe(ctrl)
    if spec.output != "force":
        raise ParameterError(f"closed_loop takes a force controller (output 'force'); this one's is {spec.output!r}")
    Pa = np.ascontiguousarray(param_array(P if P is not None else getattr(ctrl, "P", Params())))
    kernels = getattr(ctrl, "kernels", None)
    if kernels is None:
        from ..kernels import load_kernels

        kernels = load_kernels("c")
    law = ctrl.unchecked if hasattr(ctrl, "unchecked") else (lambda t, z: np.asarray(ctrl(t, z), dtype=float))

    def update(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size)
        z = np.ascontiguousarray(x, float)
        return kernels.vector_field.unchecked(z, law(float(t), z), Pa)

    def output(t, x, u, params):
        if _probe(x):
            return np.zeros(Z.size + U.size + 2)
        z = np.ascontiguousarray(x, float)
        uu = law(float(t), z)
        return np.concatenate([z, uu, kernels.tensions.unchecked(z, uu, Pa)])

    return ct.NonlinearIOSystem(update, output, states=list(STATE_LABELS), inputs=0,
                                outputs=list(STATE_LABELS) + list(INPUT_LABELS) + ["T1", "T2"],
                                name=name)
