"""Figures of a closed-loop run: the panels of the paper's Fig. 3."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..layout import GAINS, X, Z
from .palette import COLORS

__all__ = ["fig3_panels", "attitude_panels", "result_figure"]


class _Figures:
    """The few pyplot calls the figures use, on ``matplotlib.figure.Figure`` objects: no pyplot, so
    no global backend is chosen or switched (a user's interactive session is left as it is), and
    figures save headless."""

    def __init__(self):
        from matplotlib.figure import Figure
        from matplotlib.patches import Rectangle

        self._Figure = Figure
        self.Rectangle = Rectangle

    def figure(self, figsize=None):
        return self._Figure(figsize=figsize)

    def subplots(self, nrows=1, ncols=1, figsize=None, **kwargs):
        fig = self._Figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, **kwargs)

    def close(self, fig):
        fig.clear()


def _plt():
    return _Figures()


FORMATS = ("png", "pdf", "svg")


def _saver(out_dir: Path, paths: list, fmt: str = "png"):
    plt = _plt()
    if fmt not in FORMATS:
        from ..errors import ParameterError

        raise ParameterError(f"figure format must be one of {FORMATS}; got {fmt!r}")

    def save(fig, name):
        path = Path(out_dir) / f"{name}.{fmt}"
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)

    return save


def fig3_panels(res, ctrl, out_dir, fmt: str = "png") -> list[Path]:
    """Write the panels of the paper's Fig. 3 into ``out_dir`` (PNG, PDF or SVG); returns their paths.

    Lettered as the paper's: (a)-(b) the load and vehicle trajectories (3-D, and seen from above),
    (c) the position error, (d) θ and ψ, (e) the inputs, (f) the cable tensions.
    """
    plt = _plt()
    out_dir = Path(out_dir)
    t, z = res.t, res.z
    pstar = ctrl.trajectory.position(t) if len(t) else np.zeros((0, 3))
    err = z[:, Z.p] - pstar
    paths = []
    save = _saver(out_dir, paths, fmt)

    # (a) 3-D trajectory
    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    tt = np.linspace(0, t[-1] if len(t) else 0, 400)
    ps = ctrl.trajectory.position(tt)
    ax.plot(ps[:, 0], ps[:, 1], ps[:, 2], "--", color=COLORS["desired"], lw=1, label="desired $p^*$")
    ax.plot(*z[:, Z.p].T, color=COLORS["load"], label="load $p$")
    ax.plot(*z[:, Z.p1].T, color=COLORS["vehicle1"], lw=0.8, label="vehicle 1 $p_1$")
    ax.plot(*z[:, Z.p2].T, color=COLORS["vehicle2"], lw=0.8, label="vehicle 2 $p_2$")
    for k in np.linspace(0, len(t) - 1, 9).astype(int) if len(t) else []:
        for j, c in ((3, COLORS["vehicle1"]), (6, COLORS["vehicle2"])):
            ax.plot(*(np.stack([z[k, 0:3], z[k, j : j + 3]]).T), color=c, lw=0.6, alpha=0.7)
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    ax.set_title("Fig. 3(a): load and vehicle trajectories")
    ax.legend(loc="upper left", fontsize=8)
    save(fig, "fig3a_trajectory_3d")

    # (b) the same, seen from above
    fig, ax = plt.subplots(figsize=(5.6, 5.2))
    ax.plot(ps[:, 0], ps[:, 1], "--", color=COLORS["desired"], lw=1, label="desired $p^*$")
    ax.plot(*z[:, Z.p][:, :2].T, color=COLORS["load"], label="load $p$")
    ax.plot(*z[:, Z.p1][:, :2].T, color=COLORS["vehicle1"], lw=0.8, label="vehicle 1 $p_1$")
    ax.plot(*z[:, Z.p2][:, :2].T, color=COLORS["vehicle2"], lw=0.8, label="vehicle 2 $p_2$")
    ax.set_aspect("equal"), ax.grid(alpha=0.3), ax.legend(fontsize=8)
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_title("Fig. 3(b): trajectories seen from above")
    save(fig, "fig3b_trajectory_top")

    # (c) position error
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for j, lab in enumerate("xyz"):
        ax.plot(t, err[:, j], label=f"$e_{{p,{lab}}}$")
    ax.plot(t, np.linalg.norm(err, axis=1), "k", lw=1.2, label=r"$\|p - p^*\|$")
    ax.set_xlabel("t [s]"), ax.set_ylabel("position error [m]"), ax.grid(alpha=0.3), ax.legend(fontsize=8)
    ax.set_title("Fig. 3(c): load position error")
    save(fig, "fig3c_position_error")

    # (d) θ and ψ
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(t, np.degrees(res.x[:, X.theta]), label=r"$\theta$")
    ax.axhline(np.degrees(ctrl.G[GAINS.theta_star]), color="C0", ls=":", lw=1, label=r"$\theta^*$")
    ax.plot(t, np.degrees(res.x[:, X.psi]), label=r"$\psi$")
    ax.axhline(0, color="C1", ls=":", lw=1)
    ax.set_xlabel("t [s]"), ax.set_ylabel("angle [deg]"), ax.grid(alpha=0.3), ax.legend(fontsize=8)
    ax.set_title("Fig. 3(d): cable angle and yaw of the cable plane")
    save(fig, "fig3d_angles")

    # (e) inputs
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.6), sharey=True)
    for i, ax in enumerate(axes):
        ui = res.u[:, 3 * i : 3 * i + 3]
        for j, lab in enumerate("xyz"):
            ax.plot(t, ui[:, j], lw=1, label=f"$u_{{{i + 1},{lab}}}$")
        ax.plot(t, np.linalg.norm(ui, axis=1), color=COLORS[f"vehicle{i + 1}"], lw=1.4, label=rf"$\|u_{i + 1}\|$")
        ax.set_xlabel("t [s]"), ax.grid(alpha=0.3), ax.legend(fontsize=8)
        ax.set_title(f"Fig. 3(e): vehicle {i + 1} force")
    axes[0].set_ylabel("force [N]")
    save(fig, "fig3e_inputs")

    # (f) tensions
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(t, res.tensions[:, 0], color=COLORS["vehicle1"], label="$T_1$ (cable 1, to vehicle 1)")
    ax.plot(t, res.tensions[:, 1], color=COLORS["vehicle2"], label="$T_2$ (cable 2, to vehicle 2)")
    ax.set_xlabel("t [s]"), ax.set_ylabel("tension [N]"), ax.grid(alpha=0.3), ax.legend(fontsize=8)
    ax.set_title("Fig. 3(f): cable tensions")
    save(fig, "fig3f_tensions")
    return paths


def attitude_panels(res, out_dir, fmt: str = "png") -> list[Path]:
    """The attitude run's own panels (SPEC §8; not in the paper's Fig. 3): (a) γ_i, (b) the thrusts
    U_i, (c) the angular velocities ω_ri."""
    plt = _plt()
    out_dir = Path(out_dir)
    t = res.t
    paths = []
    save = _saver(out_dir, paths, fmt)

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i in range(2):
        ax.plot(t, np.degrees(res.gamma[:, i]), label=rf"$\gamma_{i + 1}$")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]"), ax.set_ylabel("attitude error [deg]"), ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8), ax.set_title(r"Attitude (a): errors $\gamma_i = \arccos(r_i^T r_i^*)$")
    save(fig, "attitude_a_errors")

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i in range(2):
        ax.plot(t, res.thrust[:, i], label=f"$U_{i + 1}$")
    ax.set_xlabel("t [s]"), ax.set_ylabel("thrust [N]"), ax.grid(alpha=0.3), ax.legend(fontsize=8)
    ax.set_title("Attitude (b): vehicle thrusts along $r_i$")
    save(fig, "attitude_b_thrusts")

    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.6), sharey=True)
    for i, ax in enumerate(axes):
        for j, lab in enumerate("xyz"):
            ax.plot(t, res.omega_r[:, 3 * i + j], lw=1, label=rf"$\omega_{{r{i + 1},{lab}}}$")
        ax.set_xlabel("t [s]"), ax.grid(alpha=0.3), ax.legend(fontsize=8)
        ax.set_title(f"Attitude (c): vehicle {i + 1}, angular velocity of $r_{i + 1}$")
    axes[0].set_ylabel("rad/s")
    save(fig, "attitude_c_angular_velocities")
    return paths


OUTCOME_COLORS = {"converged": "#2a9d8f", "not_converged": "#e9c46a", "thrust_saturated": "#f4a261",
                  "slack_cable": "#e76f51", "left_domain": "#9b2226", "non_finite": "#6d597a",
                  "invalid_initial_state": "#bbbbbb"}


def sweep_maps(result, x: str, y: str, out_dir) -> list[Path]:
    """Heat maps of a grid sweep over axes x and y: minimum tension and outcome, with the region
    where the cables stay taut and the load converges outlined (other axes: worst case)."""
    plt = _plt()
    from matplotlib.colors import ListedColormap

    xs = sorted({p[x] for p in result.params})
    ys = sorted({p[y] for p in result.params})
    tmin = np.full((len(ys), len(xs)), np.inf)
    good = np.ones((len(ys), len(xs)), dtype=bool)
    outcome = np.full((len(ys), len(xs)), "", dtype=object)
    names = list(OUTCOME_COLORS)
    worst = {n: i for i, n in enumerate(names)}
    for p, r in zip(result.params, result.rows):
        i, j = ys.index(p[y]), xs.index(p[x])
        tmin[i, j] = min(tmin[i, j], r["min_tension"] if np.isfinite(r["min_tension"]) else -np.inf)
        good[i, j] &= r["status"] == "converged"
        if not outcome[i, j] or worst.get(r["status"], 0) > worst.get(outcome[i, j], 0):
            outcome[i, j] = r["status"]
    paths = []
    save = _saver(out_dir, paths)
    xe, ye = _edges(xs), _edges(ys)  # each cell centred on its sampled value

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    shown = np.where(np.isfinite(tmin), tmin, np.nan)
    im = ax.pcolormesh(xe, ye, shown, cmap="viridis")
    fig.colorbar(im, ax=ax, label="minimum tension over the run [N]")
    if good.any() and not good.all() and len(xs) > 1 and len(ys) > 1:
        ax.contour(xs, ys, good.astype(float), levels=[0.5], colors="w", linewidths=2)
    ax.set_xlabel(_axis_label(x)), ax.set_ylabel(_axis_label(y))
    ax.set_title("Minimum tension (white: taut and converged region)")
    save(fig, f"map_min_tension_{x}_{y}")

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    codes = np.vectorize(lambda s: names.index(s) if s in names else 0)(outcome).astype(float)
    cmap = ListedColormap([OUTCOME_COLORS[n] for n in names])
    ax.pcolormesh(xe, ye, codes, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5)
    present = sorted({s for s in outcome.ravel() if s})
    handles = [plt.Rectangle((0, 0), 1, 1, color=OUTCOME_COLORS.get(s, "#000")) for s in present]
    ax.legend(handles, present, fontsize=8, loc="upper right")
    ax.set_xlabel(_axis_label(x)), ax.set_ylabel(_axis_label(y)), ax.set_title("Outcome of each run")
    save(fig, f"map_outcome_{x}_{y}")
    return paths


def _edges(values) -> np.ndarray:
    """Cell edges that centre each cell on its value (midpoints; half a step beyond the ends)."""
    v = np.asarray(values, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _axis_label(axis: str) -> str:
    """A sweep axis with its unit (sweep_spec.AXES)."""
    from ..studies.spec import AXES

    unit = AXES.get(axis, ("",))[0]
    return f"{axis} [{unit}]" if unit and unit != "1" else axis


def sweep_distributions(result, out_dir) -> list[Path]:
    """A random sweep's results: the empirical CDFs of the final error, the minimum tension and the
    peak thrust over the runs, and the mix of outcomes."""
    plt = _plt()
    paths = []
    save = _saver(out_dir, paths)
    rows = result.rows
    fig, axes = plt.subplots(2, 2, figsize=(9.6, 7.2))
    for ax, (key, label) in zip(axes.ravel(), (("final_error", "final tracking error [m]"),
                                               ("min_tension", "minimum tension over the run [N]"),
                                               ("peak_thrust", "peak vehicle force [N]"))):
        v = np.sort([r[key] for r in rows if np.isfinite(r[key])])
        if len(v):
            ax.step(v, np.arange(1, len(v) + 1) / len(rows), where="post")
        ax.set_xlabel(label), ax.set_ylabel("fraction of runs"), ax.grid(alpha=0.3)
        ax.set_title(f"empirical CDF ({len(v)} of {len(rows)} runs finite)")
    ax = axes[1, 1]
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    names = [n for n in OUTCOME_COLORS if n in counts] + sorted(set(counts) - set(OUTCOME_COLORS))
    ax.barh(names, [counts[n] for n in names], color=[OUTCOME_COLORS.get(n, "#000") for n in names])
    ax.set_xlabel("runs"), ax.set_title("outcomes")
    fig.suptitle(f"{result.spec['name']}: {len(rows)} random runs")
    save(fig, "distributions")
    return paths


def result_figure(res, trajectory=None):
    """One figure of a run (what ``SimulationResult.plot()`` returns): the position error (the load
    position when no ``trajectory`` is given), θ and ψ, the cable tensions."""
    plt = _plt()
    t = res.t
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.2), sharex=True)
    if trajectory is not None and len(t):
        axes[0].plot(t, np.linalg.norm(res.z[:, Z.p] - trajectory.position(t), axis=1))
        axes[0].set_ylabel(r"$|p - p^*|$ [m]")
    else:
        for j, c in enumerate("xyz"):
            axes[0].plot(t, res.z[:, Z.p.start + j], label=f"$p_{c}$")
        axes[0].set_ylabel("load position [m]")
        axes[0].legend()
    axes[1].plot(t, np.degrees(res.x[:, X.theta]), label=r"$\theta$")
    axes[1].plot(t, np.degrees(res.x[:, X.psi]), label=r"$\psi$")
    axes[1].set_ylabel("angle [deg]")
    axes[1].legend()
    axes[2].plot(t, res.tensions[:, 0], label="$T_1$")
    axes[2].plot(t, res.tensions[:, 1], label="$T_2$")
    axes[2].set_ylabel("tension [N]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend()
    axes[0].set_title(str(res.status))
    fig.tight_layout()
    return fig
