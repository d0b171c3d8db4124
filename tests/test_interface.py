"""Controllers by interface, not inheritance; results that describe themselves."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import slungload_codegen as slc

P = slc.Params()
Z0 = slc.paper_initial_state(P)


class Wrapped:
    """A foreign controller: the interface and nothing else (no unchecked, no C stepper)."""

    state_width = 18
    output = "force"

    def __init__(self, inner):
        self.inner = inner

    def __call__(self, t, z):
        return self.inner(t, z)


def test_the_paper_controllers_declare_what_they_are_and_share_no_inheritance():
    fa, att = slc.PaperController(P), slc.AttitudeController(P)
    assert not isinstance(att, slc.PaperController) and not isinstance(fa, slc.AttitudeController)
    assert slc.control.describe(fa) == slc.control.ControllerSpec(18, "force", 6, 4, "fully_actuated")
    assert slc.control.describe(att) == slc.control.ControllerSpec(24, "attitude", 8, 5, "attitude")
    assert isinstance(fa, slc.Controller) and isinstance(Wrapped(fa), slc.Controller)


@pytest.mark.parametrize("bad, message", [
    (lambda t, z: np.zeros(6), "declares no state_width and no output"),
    (object(), "is not callable"),
])
def test_an_undeclared_controller_is_refused_with_the_fix(bad, message):
    with pytest.raises(slc.ParameterError, match=message + r".*slc.controller\(fn, state_width=18\)"):
        slc.simulate(bad, Z0, t_final=0.1)


def test_a_wrong_declaration_is_refused():
    with pytest.raises(slc.ParameterError, match="takes states of width 18; it declares state_width = 24"):
        slc.controller(lambda t, z: np.zeros(6), state_width=24, output="force")
    with pytest.raises(slc.ParameterError, match="output must be one of"):
        slc.controller(lambda t, z: np.zeros(6), output="torque")


def test_a_foreign_controller_runs_like_the_paper_law_in_the_python_loop():
    """Euler (the states it sees are projected samples): bit for bit the Python engine's run."""
    ours = slc.simulate(slc.PaperController(P), Z0, t_final=2.0, method="euler", engine="python")
    theirs = slc.simulate(Wrapped(slc.PaperController(P)), Z0, t_final=2.0, method="euler")
    assert theirs.status.ok and np.array_equal(ours.z, theirs.z) and np.array_equal(ours.u, theirs.u)
    with pytest.raises(slc.ParameterError, match="declares a C stepper"):
        slc.simulate(Wrapped(slc.PaperController(P)), Z0, t_final=0.1, engine="c")
    with pytest.raises(slc.ParameterError, match="simulate_batch runs the fully actuated C stepper only"):
        slc.simulate_batch(Wrapped(slc.PaperController(P)), np.stack([Z0, Z0]), t_final=0.1)


def test_a_foreign_law_that_makes_a_cable_push_ends_the_run_as_slack():
    """Vehicle 1 lets go of its share of the load's weight over half a second: past ~0.7 s cable 1
    would have to push (T1 < 0), which the taut-cable model cannot; the run stops there."""
    Pa = P.array()
    g = np.array([0.0, 0.0, Pa[7]])

    def let_go(t, z):
        return np.concatenate([(Pa[1] + Pa[5] * Pa[0] * (1 - 2 * t)) * g, (Pa[2] + Pa[6] * Pa[0]) * g])

    res = slc.simulate(slc.controller(let_go), Z0, t_final=2.0, P=P)
    assert res.status.code is slc.StatusCode.SLACK_CABLE and 0.5 < res.status.time < 1.0 and len(res.t) > 50
    assert "T1 = " in res.status.message and "cable 1 is slack" in res.status.message
    assert (res.tensions > 0).all()


def test_a_foreign_output_of_the_wrong_shape_is_named():
    with pytest.raises(slc.ShapeError, match=r"returned shape \(5,\) at t = 0 s; its output 'force' has shape \(6,\)"):
        slc.simulate(slc.controller(lambda t, z: np.zeros(5)), Z0, t_final=0.1)


def test_a_foreign_controllers_own_domain_error_is_the_stop_message():
    def picky(t, z):
        if t > 0.25:
            raise slc.DomainError("my law is undefined past 0.25 s")
        return slc.PaperController(P)(t, z)

    res = slc.simulate(slc.controller(picky), Z0, t_final=1.0, method="euler")
    assert res.status.code is slc.StatusCode.LEFT_DOMAIN and res.status.message == "my law is undefined past 0.25 s"
    assert abs(res.status.time - 0.26) < 1e-12


def test_a_foreign_attitude_controller_runs_and_records_what_it_does_not_have_as_nan():
    att = slc.AttitudeController(P)
    zb0 = slc.paper_initial_state(P, attitude=True)
    foreign = slc.controller(att, state_width=24)
    ours = slc.simulate(att, zb0, t_final=1.0, method="euler", engine="python")
    theirs = slc.simulate(foreign, zb0, t_final=1.0, method="euler")
    assert isinstance(theirs, slc.AttitudeSimulationResult)
    assert np.array_equal(ours.zbar, theirs.zbar) and np.isnan(theirs.u_cl).all()


def test_results_are_labelled_and_typed():
    res = slc.simulate(slc.PaperController(P), Z0, t_final=0.5)
    assert res.state_labels[:4] == ("p_x", "p_y", "p_z", "p1_x") and len(res.state_labels) == 18
    assert res.input_labels == ("u1_x", "u1_y", "u1_z", "u2_x", "u2_y", "u2_z")
    assert res.states.shape == (18, len(res.t)) and res.inputs.shape == (6, len(res.t))
    assert type(res) is slc.SimulationResult and not hasattr(res, "zbar")
    att = slc.simulate(slc.AttitudeController(P), slc.paper_initial_state(P, attitude=True), t_final=0.5)
    assert type(att) is slc.AttitudeSimulationResult and att.gamma.shape == (len(att.t), 2)
    batch = slc.simulate_batch(slc.PaperController(P), np.stack([Z0, Z0]), t_final=0.1)
    assert batch.params.shape == (2, 8) and np.array_equal(batch.params[1], P.array())


def test_to_pandas_names_its_optional_dependency_or_returns_a_frame():
    res = slc.simulate(slc.PaperController(P), Z0, t_final=0.2)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pip install pandas"):
            res.to_pandas()
    else:
        frame = res.to_pandas()
        assert frame.shape == (len(res.t), 18 + 6 + 2 + 16) and frame.index.name == "t"


def test_plot_returns_a_figure_and_leaves_pyplot_alone():
    had_pyplot = "matplotlib.pyplot" in sys.modules
    res = slc.simulate(slc.PaperController(P), Z0, t_final=0.2)
    fig = res.plot(slc.trajectories.paper())
    assert type(fig).__name__ == "Figure" and len(fig.axes) == 3
    assert ("matplotlib.pyplot" in sys.modules) == had_pyplot
