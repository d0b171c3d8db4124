"""A result folder, written whole: what ``slungload simulate --out DIR`` writes and ``res.save(DIR)`` does.

``trajectory.npz`` (the samples with their labels and provenance), ``summary.json``, ``viewer.html``,
the panels of Fig. 3 (and the attitude panels), ``scenario.toml`` when the run came from a scenario,
and ``model.xml`` for a MuJoCo plant; into a temporary folder moved into place once complete
(:func:`~.folder.write_outputs`), so a folder is never half written.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import strict_json
from ..sim.control import describe
from .folder import check_out_dir, write_outputs
from .report import provenance, summary
from .viewer import write_viewer

__all__ = ["result_info", "write_result"]


def result_info(res, ctrl, scenario=None, argv=None, backend: str | None = None, plant=None) -> dict:
    """``summary.json`` of a run: its numbers (:func:`~.report.summary`), its provenance (with the Plant
    ``plant`` that ran, where given) and settings."""
    kernels = describe(ctrl).kernels
    backend = backend or (scenario["backend"] if scenario else getattr(kernels, "backend", None))
    info = summary(res, ctrl)
    info["provenance"] = provenance(scenario, ctrl, res, backend, argv, plant)
    info["scenario"] = scenario["name"] if scenario else None
    info["backend"] = backend
    info["attitude"] = hasattr(res, "zbar")
    info["control_rate_hz"] = res.control_rate
    info["substeps"] = res.substeps
    if res.saturated is not None:
        info["saturated_samples"] = int(res.saturated.sum())
    return info


def write_result(res, ctrl, out, *, scenario=None, argv=None, plant=None, force: bool = False, figures: bool = True,
                 figure_format: str = "png", title: str | None = None) -> dict:
    """Write the result folder of ``res`` (run by ``ctrl``) to ``out``; returns its ``summary.json``.
    ``plant``: the Plant it ran on, recorded in the provenance (a MuJoCo plant's ``model.xml`` is
    written too, with a keyframe of the first sample).  An existing folder is replaced only with ``force`` and only if this tool wrote it."""
    from ..sim.mujoco import MujocoPlant
    from ..studies.scenario import scenario_toml
    from .plots import attitude_panels, fig3_panels

    out = Path(out)
    check_out_dir(out, force)
    info = result_info(res, ctrl, scenario, argv, plant=plant)
    attitude = hasattr(res, "zbar")
    trajectory = describe(ctrl).trajectory
    title = title or (f"slungload: {scenario['name']}" if scenario else "slungload run")

    def write(tmp: Path):
        arrays = dict(t=res.t, z=res.z, u=res.u, tensions=res.tensions, x=res.x,
                      state_labels=np.array(res.state_labels), input_labels=np.array(res.input_labels),
                      transformed_labels=np.array(res.transformed_labels),
                      provenance=np.array(strict_json.dumps(info["provenance"])))
        if trajectory is not None:
            arrays["p_star"] = trajectory.position(res.t) if len(res.t) else np.zeros((0, 3))
        if attitude:
            arrays.update(zbar=res.zbar, thrust=res.thrust, omega_r=res.omega_r, gamma=res.gamma, u_cl=res.u_cl)
        np.savez(tmp / "trajectory.npz", **arrays)
        if scenario is not None:
            (tmp / "scenario.toml").write_text(scenario_toml(scenario), encoding="utf-8")
        if isinstance(plant, MujocoPlant):  # the engine's model, to open in MuJoCo's own viewer
            z0 = (res.zbar if attitude else res.z)[0] if len(res.t) else None  # a keyframe: it opens there
            (tmp / "model.xml").write_text(plant.mjcf(ctrl.P, res.dt / res.substeps, z0))
        write_viewer(res, tmp / "viewer.html", trajectory, title=title)
        if figures and trajectory is not None:
            fig3_panels(res, ctrl, tmp, figure_format)
            if attitude:
                attitude_panels(res, tmp, figure_format)
        (tmp / "summary.json").write_text(strict_json.dumps(info, indent=2) + "\n")

    write_outputs(out, force, write)
    return info
