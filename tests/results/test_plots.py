"""The plots on their own: every file of PLOT_FILES, from plain arrays, with and without
obstacles, GA placements and a heading."""

from __future__ import annotations

import numpy as np
from PIL import Image

from wmm.collision import Box, Cylinder, Sphere
from wmm.results import PLOT_FILES, PlotData, write_plots


def _data(obstacles, n=200, phi=True, events=((1.0, 0.5, 0.2),)):
    t = np.linspace(0.0, 10.0, n)
    q = np.column_stack([t * 0.3, np.sin(t), 0.1 * t, np.zeros(n), 0.3 + 0 * t, -1.2 + 0 * t])
    X = np.column_stack([q[:, 0] + 0.5, q[:, 1], 0.5 + 0 * t, q[:, 0], q[:, 1]])
    return PlotData(
        t,
        q,
        X,
        X + 0.01,
        0.1 + 0.05 * np.cos(t),
        np.linspace(2.0, 0.5, n),
        ("joint_1", "joint_2", "joint_3"),
        obstacles,
        np.array([3.5, 0.0, 0.5, 3.0, 0.0]),
        phi_d=0.1 * t if phi else None,
        ga_events=list(events),
        thresholds={"GA threshold": 0.08, "floor": 0.02},
        rho_0=1.0,
        title="synthetic",
        arm_kinds=["revolute"] * 3,
        ground_clearance=np.full(n, 0.3),
        ground_rho_0=0.1,
    )


def test_every_plot_is_a_png(tmp_path):
    obstacles = [
        Cylinder(1.0, 1.5, 0.5),
        Sphere((2.0, -1.5, 0.5), 0.4),
        Box((2.5, 1.5, 0.5), (0.6, 0.4, 1.0), 0.3),
    ]
    paths = write_plots(tmp_path, _data(obstacles))
    assert sorted(p.name for p in paths) == sorted(PLOT_FILES)
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 300 and im.size[1] > 200
            # not a blank page: more than a handful of colours
            assert len(im.convert("RGB").getcolors(maxcolors=1_000_000) or ()) > 20, p.name


def test_plots_without_obstacles_heading_or_ga(tmp_path):
    paths = write_plots(tmp_path, _data([], phi=False, events=()))
    assert sorted(p.name for p in paths) == sorted(PLOT_FILES)


def test_many_obstacles_are_drawn_as_collections(tmp_path):
    """Past MAX_SMOOTH_OBSTACLES the obstacles are one collection per figure (issue 11 item
    11: 10,000 cylinders took 98 s to plot one patch and one surface at a time); the faces
    cover each body and the figures are still drawn."""
    from wmm.results import plots

    cyl, box = Cylinder(1.0, 2.0, 0.5, height=1.5), Box((0.0, 0.0, 0.5), (2.0, 1.0, 1.0), 0.0)
    faces = plots._faces_3d(cyl, n=12)
    assert len(faces) == 12
    pts = np.vstack(faces)
    assert np.allclose(np.hypot(pts[:, 0] - 1.0, pts[:, 1] - 2.0), 0.5)
    assert (pts[:, 2].min(), pts[:, 2].max()) == (0.0, 1.5)
    box_pts = np.vstack(plots._faces_3d(box))
    assert len(plots._faces_3d(box)) == 6
    assert np.allclose(np.abs(box_pts[:, :2]), [1.0, 0.5]) and np.allclose(
        sorted(set(np.round(box_pts[:, 2], 9))), [0.0, 1.0]
    )
    rng = np.random.default_rng(3)
    many = [Cylinder(float(x), float(y), 0.2) for x, y in rng.uniform(-20, 20, (300, 2))]
    assert len(many) > plots.MAX_SMOOTH_OBSTACLES
    assert plots._legend_loc(many) != "best" and plots._legend_loc(many[:3]) == "best"
    paths = write_plots(tmp_path, _data([*many, Sphere((2.0, -1.5, 0.5), 0.4), box]))
    assert sorted(p.name for p in paths) == sorted(PLOT_FILES)


def test_no_text_leaves_the_figure(tmp_path, monkeypatch):
    """The fixed margins (plots._MARGINS) hold every label, title, tick label and legend, also
    for long tick labels: tiny errors (0.0002 m), large coordinates (-1234 m), no heading."""
    from matplotlib.figure import Figure

    save = Figure.savefig
    checked = []

    def checking_savefig(fig, path, *args, **kwargs):
        # What is drawn (visible ticks within the view, labels, titles, legends), in inches.
        drawn = fig.get_tightbbox(fig.canvas.get_renderer())
        width, height = fig.get_size_inches()
        assert drawn.x0 >= -0.01 and drawn.y0 >= -0.01, (path, drawn)
        assert drawn.x1 <= width + 0.01 and drawn.y1 <= height + 0.01, (path, drawn)
        checked.append(path)
        return save(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", checking_savefig)
    obstacles = [Cylinder(1.0, 1.5, 0.5)]
    small = _data(obstacles)
    small.X_d = small.X + 2e-4 * np.sin(small.t)[:, None]
    large = _data(obstacles, phi=False)
    for a in (large.q, large.X, large.X_d):
        a[:, :2] -= 1234.5
    large.goal = large.goal - np.array([1234.5, 1234.5, 0.0, 1234.5, 1234.5])
    for k, d in enumerate((small, large)):
        out = tmp_path / str(k)
        out.mkdir()
        assert len(write_plots(out, d)) == len(PLOT_FILES)
    assert len(checked) == 2 * len(PLOT_FILES)
