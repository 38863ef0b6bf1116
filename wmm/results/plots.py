"""The plots of a run, after the paper's Figs. 3-8, plus manipulability and clearance.

| file | paper | shows |
| --- | --- | --- |
| ``fig3_joint_angles.png`` | Fig. 3 | arm joint angles [deg] over time |
| ``fig4_base_displacement.png`` | Fig. 4 | platform position x_c, y_c over time |
| ``fig5_path_3d.png`` | Fig. 5 | desired and travelled end-effector path in 3-D, with the obstacles |
| ``fig6_ee_errors.png`` | Fig. 6 | end-effector position errors over time |
| ``fig7_platform_path.png`` | Fig. 7 | desired and travelled platform path in the plane, with the obstacles |
| ``fig8_platform_errors.png`` | Fig. 8 | platform position and heading errors over time |
| ``manipulability.png`` | | arm manipulability and the thresholds, GA runs marked |
| ``clearance.png`` | | smallest robot-obstacle distance and rho_0; the arm's height above the ground |
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from types import SimpleNamespace

import numpy as np

__all__ = ["PLOT_FILES", "PlotData", "agg_pyplot", "write_plots"]

#: ``Figure.subplots_adjust`` margins [fraction of the figure] of the time plots (7 x 4 in),
#: Fig. 7 (7 x 6 in, equal axes) and Fig. 5 (3-D). Not ``tight_layout``: that draws every
#: text once more to measure it, a quarter of the plots' time. The left margin
#: is the least of these; :func:`_left_margin` widens it for long tick labels
#: (tests/results/test_plots.py checks that no text leaves the figure).
_MARGINS = {
    "time": {"left": 0.11, "right": 0.97, "bottom": 0.12, "top": 0.92},
    "plane": {"left": 0.1, "right": 0.97, "bottom": 0.08, "top": 0.94},
    "3d": {"left": 0.0, "right": 1.0, "bottom": 0.06, "top": 0.95},
}

PLOT_FILES = (
    "fig3_joint_angles.png",
    "fig4_base_displacement.png",
    "fig5_path_3d.png",
    "fig6_ee_errors.png",
    "fig7_platform_path.png",
    "fig8_platform_errors.png",
    "manipulability.png",
    "clearance.png",
)


class PlotData:
    """What the plots need, as plain arrays (so a finished run's CSV can be plotted again).

    Args:
        t: (N,) [s]; q: (N, nq); X: (N, 5); X_d: (N, 5); arm_manipulability: (N,);
        clearance: (N,) [m]; arm_names: joint names; obstacles: the scene's obstacles;
        goal: (5,) targets; phi_d: (N,) desired heading [rad] or None;
        ga_events: [(t, x, y)] temporary targets; thresholds: name -> value for the
        manipulability plot; rho_0: [m]; title: run name; arm_kinds: URDF joint
        types; ground_clearance: (N,) [m] the arm's lowest point above the ground,
        or None; ground_rho_0: [m] its influence distance (0: off).
    """

    def __init__(
        self,
        t,
        q,
        X,
        X_d,
        arm_manipulability,
        clearance,
        arm_names: Sequence[str],
        obstacles,
        goal,
        phi_d=None,
        ga_events=(),
        thresholds=None,
        rho_0: float = 1.0,
        title: str = "",
        arm_kinds: Sequence[str] | None = None,
        ground_clearance=None,
        ground_rho_0: float = 0.0,
    ) -> None:
        self.t, self.q, self.X, self.X_d = (np.asarray(a, float) for a in (t, q, X, X_d))
        self.w = np.asarray(arm_manipulability, float)
        self.clearance = np.asarray(clearance, float)
        self.ground_clearance = (
            np.full(len(self.t), np.inf)
            if ground_clearance is None
            else np.asarray(ground_clearance, float)
        )
        self.ground_rho_0 = float(ground_rho_0)
        self.arm_names = list(arm_names)
        self.obstacles = [_shape(ob) for ob in obstacles]
        self.goal = np.asarray(goal, float)
        self.phi_d = None if phi_d is None else np.asarray(phi_d, float)
        self.ga_events = list(ga_events)
        self.thresholds = dict(thresholds or {})
        self.rho_0 = rho_0
        self.title = title
        #: URDF joint type of each arm joint ("prismatic" ones are plotted in m, not deg).
        self.arm_kinds = (
            list(arm_kinds) if arm_kinds is not None else ["revolute"] * len(self.arm_names)
        )


def _shape(ob) -> SimpleNamespace:
    """What the plots read of an obstacle: its kind (the class's name) and its dataclass
    fields (another class's attributes), a mesh's hull as its vertices only: plain values,
    so the plots do not depend on :mod:`wmm.collision`."""
    if isinstance(ob, SimpleNamespace) and hasattr(ob, "kind"):
        return ob
    if dataclasses.is_dataclass(ob):
        attrs = {f.name: getattr(ob, f.name) for f in dataclasses.fields(ob) if f.name != "hull"}
    else:  # an obstacle of the caller's own class: its attributes
        attrs = {k: v for k, v in getattr(ob, "__dict__", {}).items() if k != "hull"}
    if hasattr(ob, "hull"):
        attrs["hull"] = SimpleNamespace(vertices=np.asarray(ob.hull.vertices, dtype=float))
    return SimpleNamespace(kind=type(ob).__name__, **attrs)


def _kind(ob) -> str:
    """An obstacle's kind: a :func:`_shape`'s, or the obstacle's class name."""
    return ob.kind if isinstance(ob, SimpleNamespace) else type(ob).__name__


def _footprint(ob):
    """The obstacle's footprint in the plane as a matplotlib patch (``None`` if it has none)."""
    import matplotlib.patches as mp

    name = _kind(ob)
    if name == "Cylinder":
        return mp.Circle((ob.x, ob.y), ob.radius)
    if name == "Sphere":
        return mp.Circle(ob.center[:2], ob.radius)
    if name == "Box":
        sx, sy = ob.size[0], ob.size[1]
        c, s = np.cos(ob.yaw), np.sin(ob.yaw)
        corners = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2.0
        pts = corners @ np.array([[c, s], [-s, c]]) + np.array(ob.center[:2])
        return mp.Polygon(pts, closed=True)
    # Mesh: its hull's footprint
    v = np.asarray(ob.hull.vertices)[:, :2] if hasattr(ob, "hull") else None
    if v is None:
        return None
    c, s = np.cos(ob.yaw), np.sin(ob.yaw)
    v = v @ np.array([[c, s], [-s, c]]) + np.asarray(ob.position)[:2]
    from scipy.spatial import ConvexHull

    return mp.Polygon(v[ConvexHull(v).vertices], closed=True)


def _footprints(ax, obstacles, rho_0: float) -> None:
    """Every obstacle's footprint, and the influence ring (radius + rho_0) of each cylinder,
    as two collections: one artist each, however many obstacles (10,000 patches added one
    by one take a minute to draw)."""
    import matplotlib.patches as mp
    from matplotlib.collections import PatchCollection

    patches = [p for p in (_footprint(ob) for ob in obstacles) if p is not None]
    if patches:
        ax.add_collection(
            PatchCollection(patches, facecolor="0.7", edgecolor="0.7", alpha=0.7, linewidth=0.5)
        )
    rings = [
        mp.Circle((ob.x, ob.y), ob.radius + rho_0)
        for ob in obstacles
        if rho_0 > 0 and _kind(ob) == "Cylinder"
    ]
    if rings:
        ax.add_collection(
            PatchCollection(rings, facecolor="none", edgecolor="0.5", linestyle=":", linewidth=1.0)
        )


#: Above this many obstacles, Fig. 5 draws them as one coarse collection of faces
#: instead of one smooth surface each (which costs about 10 ms per obstacle).
MAX_SMOOTH_OBSTACLES = 50


def _legend_loc(obstacles) -> str:
    """``best`` for a few obstacles; a fixed corner for many (matplotlib's search for the
    best place tests every path of every obstacle: 40 s for 2,000 of them)."""
    return "best" if len(obstacles) <= MAX_SMOOTH_OBSTACLES else "upper right"


def _faces_3d(ob, n: int = 12) -> list[np.ndarray]:
    """Coarse faces of an obstacle for one ``Poly3DCollection``: a cylinder's ``n`` side
    quads, a sphere's latitude-longitude quads, a box's six faces (meshes: none)."""
    name = _kind(ob)
    th = np.linspace(0.0, 2.0 * np.pi, n + 1)
    if name == "Cylinder":
        x, y = ob.x + ob.radius * np.cos(th), ob.y + ob.radius * np.sin(th)
        z0, z1 = ob.z_min, ob.z_min + ob.height
        return [
            np.array(
                [
                    [x[i], y[i], z0],
                    [x[i + 1], y[i + 1], z0],
                    [x[i + 1], y[i + 1], z1],
                    [x[i], y[i], z1],
                ]
            )
            for i in range(n)
        ]
    if name == "Sphere":
        c = np.asarray(ob.center, dtype=float)
        lat = np.linspace(0.0, np.pi, n // 2 + 1)

        def pt(a, b):
            return c + ob.radius * np.array(
                [np.cos(a) * np.sin(b), np.sin(a) * np.sin(b), np.cos(b)]
            )

        return [
            np.array(
                [
                    pt(th[i], lat[j]),
                    pt(th[i + 1], lat[j]),
                    pt(th[i + 1], lat[j + 1]),
                    pt(th[i], lat[j + 1]),
                ]
            )
            for i in range(n)
            for j in range(len(lat) - 1)
        ]
    if name == "Box":
        sx, sy, sz = np.asarray(ob.size, dtype=float) / 2.0
        c, s = np.cos(ob.yaw), np.sin(ob.yaw)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        v = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
        v = v @ R.T + np.asarray(ob.center, dtype=float)
        quads = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
        return [v[list(f)] for f in quads]
    return []


def _obstacles_3d(ax, obstacles) -> None:
    """Fig. 5's obstacles: smooth surfaces for a few, one collection of faces for many."""
    if len(obstacles) <= MAX_SMOOTH_OBSTACLES:
        for ob in obstacles:
            _obstacle_3d(ax, ob)
        return
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    faces = [f for ob in obstacles for f in _faces_3d(ob)]
    if faces:
        ax.add_collection3d(Poly3DCollection(faces, facecolor="0.6", alpha=0.35, linewidth=0))


def _obstacle_3d(ax, ob, color="0.6"):
    name = _kind(ob)
    if name == "Cylinder":
        th = np.linspace(0, 2 * np.pi, 40)
        z = np.array([ob.z_min, ob.z_min + ob.height])
        TH, Z = np.meshgrid(th, z)
        ax.plot_surface(
            ob.x + ob.radius * np.cos(TH),
            ob.y + ob.radius * np.sin(TH),
            Z,
            color=color,
            alpha=0.35,
            linewidth=0,
        )
    elif name == "Sphere":
        u, v = np.mgrid[0 : 2 * np.pi : 30j, 0 : np.pi : 15j]
        cx, cy, cz = ob.center
        ax.plot_surface(
            cx + ob.radius * np.cos(u) * np.sin(v),
            cy + ob.radius * np.sin(u) * np.sin(v),
            cz + ob.radius * np.cos(v),
            color=color,
            alpha=0.35,
            linewidth=0,
        )
    elif name == "Box":
        sx, sy, sz = ob.size
        c, s = np.cos(ob.yaw), np.sin(ob.yaw)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        corners = np.array(
            [
                [x, y, z]
                for x in (-sx / 2, sx / 2)
                for y in (-sy / 2, sy / 2)
                for z in (-sz / 2, sz / 2)
            ]
        )
        pts = corners @ R.T + np.array(ob.center)
        for i in range(8):
            for j in range(i + 1, 8):
                if np.count_nonzero(corners[i] != corners[j]) == 1:
                    ax.plot(*pts[[i, j]].T, color=color, linewidth=0.8)


def _left_margin(fig, ax, least: float) -> float:
    """The left margin [fraction of the figure's width] that holds the y tick labels and the
    y label of the 2-D axes ``ax``: the labels' widths as the renderer measures them, with
    matplotlib's paddings, and at least ``least``."""
    axis = ax.yaxis
    lo, hi = sorted(ax.get_ylim())
    locs = [v for v in axis.get_majorticklocs() if lo <= v <= hi]
    labels = [s for s in axis.get_major_formatter().format_ticks(locs) if s]
    if not labels:
        return least
    renderer = fig.canvas.get_renderer()
    prop = axis.get_ticklabels()[0].get_fontproperties()
    widest = max(renderer.get_text_width_height_descent(s, prop, ismath=False)[0] for s in labels)
    label = axis.label
    label_h = renderer.get_text_width_height_descent(
        "Ag", label.get_fontproperties(), ismath=False
    )[1]
    # tick length and pad (3.5 + 3.5 pt), label pad (4 pt), a 6 pt edge: 17 pt in all.
    inches = (widest + (label_h if label.get_text() else 0.0)) / fig.dpi + 17.0 / 72.0
    return max(least, inches / fig.get_figwidth())


def write_plots(out_dir: Path, d: PlotData, names: Sequence[str] = PLOT_FILES) -> list[Path]:
    """Write the files ``names`` (of :data:`PLOT_FILES`, all by default) into ``out_dir``;
    return their paths, in the order of ``names``. Each figure is drawn on its own: a part
    of them has the same pixels as when all are drawn.

    Raises:
        ValueError: a name not in :data:`PLOT_FILES`.
    """
    unknown = [n for n in names if n not in _FIGURES]
    if unknown:
        raise ValueError(f"no such plot: {', '.join(unknown)} (known: {', '.join(PLOT_FILES)})")
    plt = agg_pyplot()
    paths = []
    for name in names:
        fig, layout = _FIGURES[name](plt, d)
        p = Path(out_dir) / name
        margins = dict(_MARGINS[layout])
        if layout != "3d":
            margins["left"] = _left_margin(fig, fig.axes[0], margins["left"])
        fig.subplots_adjust(**margins)
        # zlib level 1: the same pixels (PNG is lossless), 7 % larger files, a sixth of the
        # plots' time less than the default level 6
        fig.savefig(p, dpi=110, pil_kwargs={"compress_level": 1})
        plt.close(fig)
        paths.append(p)
    return paths


def agg_pyplot():
    """matplotlib's pyplot on the Agg backend (files only, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _suffix(d: PlotData) -> str:
    return f" ({d.title})" if d.title else ""


def _fig3_joint_angles(plt, d: PlotData):
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, name in enumerate(d.arm_names):
        ax.plot(d.t, np.degrees(d.q[:, 3 + i]), label=name)
    ax.set(
        xlabel="time [s]",
        ylabel="arm joint angle [deg]",
        title="Joint angles (Fig. 3)" + _suffix(d),
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    return fig, "time"


def _fig4_base_displacement(plt, d: PlotData):
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(d.t, d.q[:, 0], label="x_c")
    ax.plot(d.t, d.q[:, 1], label="y_c")
    ax.set(
        xlabel="time [s]",
        ylabel="platform position [m]",
        title="Mobile base displacement (Fig. 4)" + _suffix(d),
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return fig, "time"


def _fig5_path_3d(plt, d: PlotData):
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    _obstacles_3d(ax, d.obstacles)
    ax.plot(*d.X_d[:, :3].T, "--", color="tab:blue", label="desired end-effector")
    ax.plot(*d.X[:, :3].T, color="tab:red", label="end-effector")
    ax.plot(d.X[:, 3], d.X[:, 4], np.zeros(len(d.t)), color="tab:green", label="platform")
    ax.scatter(*d.goal[:3], color="k", marker="*", s=80, label="target")
    ax.set(
        xlabel="X [m]",
        ylabel="Y [m]",
        zlabel="Z [m]",
        title="End-effector path and obstacles (Fig. 5)",
    )
    zmax = max(
        [2.0]
        + [float(getattr(ob, "z_min", 0.0) + getattr(ob, "height", 0.0)) for ob in d.obstacles]
    )
    ax.set_zlim(0, zmax)
    _equal_xy(ax, np.vstack([d.X[:, :2], d.X[:, 3:]]), d.obstacles)
    span = float(np.diff(ax.get_xlim())[0])
    ax.set_box_aspect((1.0, 1.0, min(1.0, max(0.25, 3.0 * zmax / span))))
    ax.legend(fontsize=8, loc=_legend_loc(d.obstacles))
    return fig, "3d"


def _fig6_ee_errors(plt, d: PlotData):
    fig, ax = plt.subplots(figsize=(7, 4))
    e = d.X_d - d.X
    for i, n in enumerate(("x", "y", "z")):
        ax.plot(d.t, e[:, i], label=f"error of {n} [m]")
    ax.set(
        xlabel="time [s]",
        ylabel="error [m]",
        title="End-effector position errors (Fig. 6)" + _suffix(d),
    )
    ax.grid(alpha=0.3)
    ax.legend()
    return fig, "time"


def _fig7_platform_path(plt, d: PlotData):
    fig, ax = plt.subplots(figsize=(7, 6))
    _footprints(ax, d.obstacles, d.rho_0)
    ax.plot(d.X_d[:, 3], d.X_d[:, 4], "--", color="tab:blue", label="desired platform")
    ax.plot(d.X[:, 3], d.X[:, 4], color="tab:green", label="platform")
    ax.plot(d.X[:, 0], d.X[:, 1], color="tab:red", lw=0.8, alpha=0.7, label="end-effector")
    if d.ga_events:
        g = np.array([(x, y) for _, x, y in d.ga_events])
        ax.scatter(
            g[:, 0], g[:, 1], marker="x", color="tab:purple", label="GA placements", zorder=5
        )
    ax.scatter(*d.goal[:2], color="k", marker="*", s=80, label="end-effector target", zorder=5)
    ax.scatter(*d.goal[3:], color="tab:green", marker="o", s=30, label="platform target", zorder=5)
    ax.set(
        xlabel="X [m]", ylabel="Y [m]", title="Platform path and obstacles (Fig. 7)" + _suffix(d)
    )
    ax.set_aspect("equal")
    ax.autoscale()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc=_legend_loc(d.obstacles))
    return fig, "plane"


def _fig8_platform_errors(plt, d: PlotData):
    fig, ax = plt.subplots(figsize=(7, 4))
    e = d.X_d - d.X
    ax.plot(d.t, e[:, 3], label="error of x [m]")
    ax.plot(d.t, e[:, 4], label="error of y [m]")
    if d.phi_d is not None:
        dphi = np.angle(np.exp(1j * (d.phi_d - d.q[:, 2])))
        ax.plot(d.t, dphi, label="error of phi [rad]")
    ax.set(xlabel="time [s]", ylabel="error", title="Platform errors (Fig. 8)" + _suffix(d))
    ax.grid(alpha=0.3)
    ax.legend()
    return fig, "time"


def _manipulability(plt, d: PlotData):
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(d.t, d.w, color="tab:blue", label="arm manipulability")
    for (name, value), ls in zip(d.thresholds.items(), ("--", ":", "-."), strict=False):
        ax.axhline(value, ls=ls, color="0.4", label=f"{name} = {value:g}")
    for te, _, _ in d.ga_events:
        ax.axvline(te, color="tab:purple", alpha=0.4, lw=0.8)
    ax.set(
        xlabel="time [s]",
        ylabel="sqrt(det(J_arm J_arm^T))",
        title="Arm manipulability (GA runs: purple lines)" + _suffix(d),
    )
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig, "time"


def _clearance(plt, d: PlotData):
    t = d.t
    fig, ax = plt.subplots(figsize=(7, 4))
    c = np.where(np.isfinite(d.clearance), d.clearance, np.nan)
    g = np.where(np.isfinite(d.ground_clearance), d.ground_clearance, np.nan)
    finite = c[np.isfinite(c)]
    finite_g = g[np.isfinite(g)]
    ax.set(xlabel="time [s]", ylabel="clearance [m]", title="Clearance" + _suffix(d))
    if finite.size:
        ax.plot(t, c, label="smallest robot-obstacle distance")
        ax.axhline(d.rho_0, ls="--", color="0.4", label=f"rho_0 = {d.rho_0:g} m")
    if finite_g.size:
        ax.plot(t, g, color="tab:brown", label="arm's lowest point above the ground")
        if d.ground_rho_0 > 0.0:
            ax.axhline(
                d.ground_rho_0,
                ls=":",
                color="tab:brown",
                label=f"ground rho_0 = {d.ground_rho_0:g} m",
            )
    if finite.size or finite_g.size:
        ax.axhline(0.0, color="tab:red", lw=0.8)
        low = min([0.0, *(float(a.min()) for a in (finite, finite_g) if a.size)])
        ax.set_ylim(bottom=low)
        if not finite.size:
            ax.text(0.98, 0.95, "no obstacles", transform=ax.transAxes, ha="right", va="top")
        ax.legend(fontsize=8)
    else:
        ax.text(
            0.5,
            0.5,
            "no obstacles",
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=14,
            color="0.4",
        )
        if len(t):
            ax.set_xlim(t[0], max(t[-1], t[0] + 1e-3))
    ax.grid(alpha=0.3)
    return fig, "time"


#: file name -> ``draw(pyplot, data) -> (figure, layout)``, in the order of :data:`PLOT_FILES`.
_FIGURES = dict(
    zip(
        PLOT_FILES,
        (
            _fig3_joint_angles,
            _fig4_base_displacement,
            _fig5_path_3d,
            _fig6_ee_errors,
            _fig7_platform_path,
            _fig8_platform_errors,
            _manipulability,
            _clearance,
        ),
        strict=True,
    )
)


def _equal_xy(ax, pts, obstacles):
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    for ob in obstacles:
        c = np.array(getattr(ob, "center", (getattr(ob, "x", 0.0), getattr(ob, "y", 0.0))))[:2]
        r = float(getattr(ob, "radius", 0.0))
        lo, hi = np.minimum(lo, c - r), np.maximum(hi, c + r)
    mid, half = (lo + hi) / 2, max(hi - lo) / 2 + 0.5
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
