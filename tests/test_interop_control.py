"""python-control systems of the model and the closed loop (the optional `control` extra)."""

from __future__ import annotations

import control as ct  # requirements-dev.txt pins it: the extra is tested, not skipped
import numpy as np
import pytest

import slungload_codegen as slc
from slungload_codegen.interop import control as slctl

P = slc.Params()
Z0 = slc.paper_initial_state(P)


def test_the_paper_run_through_python_control_matches_simulate():
    """solve_ivp's RK45 at 1e-10 against our RK4 at dt = 0.01: they agree to RK4's own error, which
    RK4 at dt/4 measures (9.4e-9 m on this machine); allowed: twice that, plus 1e-9."""
    ctrl = slc.PaperController(P)
    cl = slctl.closed_loop(ctrl)
    t = np.linspace(0.0, 10.0, 1001)
    resp = ct.input_output_response(cl, t, X0=Z0, solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-10))
    ours = slc.simulate(ctrl, Z0, t_final=10.0, dt=0.01)
    finer = slc.simulate(ctrl, Z0, t_final=10.0, dt=0.0025)
    rk4_error = np.abs(ours.z - finer.z[::4]).max()
    assert np.abs(resp.states.T - ours.z).max() < 2 * rk4_error + 1e-9
    T = resp.outputs[resp.output_labels.index("T1"):, :].T
    assert np.abs(T - ours.tensions).max() < 1e-6 and (T > 0).all()


@pytest.mark.filterwarnings("ignore:Unused output")  # the states as outputs are not all wired: on purpose
def test_systems_are_labelled_and_work_with_linearize_and_interconnect():
    plant = slctl.plant(P)
    assert plant.state_labels[:3] == ["p_x", "p_y", "p_z"] and plant.input_labels[0] == "u1_x"
    assert plant.output_labels[-2:] == ["T1", "T2"]
    u0 = slc.PaperController(P)(0.0, Z0)
    lin = ct.linearize(plant, Z0, u0)
    A, B = slc.load_kernels("c").vector_field_jacobian(Z0, u0, P)
    assert np.abs(lin.A - A).max() < 1e-5 * (1 + np.abs(A).max()) and np.abs(lin.B - B).max() < 1e-5
    # a constant-force source interconnected with the plant: python-control does the wiring
    hold = ct.NonlinearIOSystem(None, lambda t, x, u, p: u0, inputs=0, outputs=list(plant.input_labels),
                                name="hold")
    loop = ct.interconnect([hold, plant], inplist=[], outlist=["slungload.T1", "slungload.T2"])
    resp = ct.input_output_response(loop, [0.0, 0.05], X0=Z0)
    assert resp.outputs.shape == (2, 2) and np.allclose(resp.outputs[:, 0], slc.load_kernels("c").tensions(Z0, u0, P))


def test_the_all_zero_probe_is_answered_and_nothing_else_is_hidden():
    cl = slctl.closed_loop(slc.PaperController(P))
    assert np.array_equal(cl._rhs(0.0, np.zeros(18), np.zeros(0)), np.zeros(18))
    bad = Z0.copy()
    bad[3:6] = bad[:3]  # a cable of length zero, not the probe
    with pytest.raises(slc.SlungloadError):
        cl._rhs(0.0, bad, np.zeros(0))


def test_closed_loop_takes_force_controllers_only():
    with pytest.raises(slc.ParameterError, match="takes a force controller"):
        slctl.closed_loop(slc.AttitudeController(P))


@pytest.mark.parametrize("system", ["plant", "closed_loop"])
def test_the_adapters_check_states_as_the_kernels_do(system):
    """NaN, a cable twice its length and a wrong-length state are named errors, not NaN tensions,
    finite nonsense or a broadcast error."""
    if system == "plant":
        sys_ = slctl.plant(P)
        u = slc.PaperController(P)(0.0, Z0)
    else:
        sys_ = slctl.closed_loop(slc.PaperController(P))
        u = np.zeros(0)
    nan = Z0.copy()
    nan[4] = np.nan
    stretched = Z0.copy()
    stretched[3:6] = 2 * Z0[3:6]  # cable 1 twice its length
    for fn in (sys_._rhs, sys_._out):
        with pytest.raises(slc.NonFiniteError, match="the state x holds a non-finite value"):
            fn(0.0, nan, u)
        with pytest.raises(slc.DomainError, match=r"not a state of the model: .*\|p1 - p\| = 1"):
            fn(0.0, stretched, u)
        with pytest.raises(slc.ShapeError, match=r"shape \(\.\.\., 18\); got \(17,\)"):
            fn(0.0, Z0[:17], u)
    if system == "plant":
        with pytest.raises(slc.ShapeError, match=r"the input u is expected to have shape \(\.\.\., 6\); got \(5,\)"):
            sys_._rhs(0.0, Z0, u[:5])
        with pytest.raises(slc.NonFiniteError, match="the input u"):
            sys_._out(0.0, Z0, np.full(6, np.inf))


def test_a_foreign_law_in_the_closed_loop_has_its_output_checked():
    cl = slctl.closed_loop(slc.controller(lambda t, z: "thrust"))
    with pytest.raises(slc.DTypeError, match="must be \\(6,\\) real numbers"):
        cl._rhs(0.0, Z0, np.zeros(0))
