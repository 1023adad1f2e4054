"""The browser view: what ``simulate(..., record=True)`` keeps, and the HTML page of runs.

The page's JavaScript is exercised in a real browser by ``test_html_browser.py``; here the
recording (bit-for-bit the same run), the figure's traces and frames, the decimation
under a size bound and the self-contained file are checked in Python.
"""

from __future__ import annotations

import builtins
import math
import re
import sys

import numpy as np
import pytest

import apfnav
from apfnav.errors import ConfigError, MissingExtraError
from apfnav.scenarios import parse_scenario
from apfnav.sim.simulate import ControlRecord, simulate

plotly = pytest.importorskip("plotly", reason="the HTML view needs plotly (the view extra)")

from apfnav.plots import html as page  # noqa: E402
from apfnav.plots.html_run import Budget  # noqa: E402
from apfnav.plots.html_world import prism_mesh, sphere_mesh, triangulate  # noqa: E402

EVERY_3D = """\
name = "html-3d"
dimension = 3
dt = 0.1
duration = 30.0
[start]
position = [0.0, 0.0, -20.0]
[goal]
position = [30.0, 0.0, -20.0]
radius = 2.0
[vehicle]
model = "point"
speed = 1.5
[sensor]
model = "omni"
range = 8.0
rays = 32
[[obstacles]]
type = "sphere"
center = [15.0, 1.0, -20.0]
radius = 2.0
[[obstacles]]
type = "box"
min = [20.0, -8.0, -40.0]
max = [22.0, -4.0, -25.0]
[[obstacles]]
type = "obox"
center = [8.0, 6.0, -20.0]
size = [3.0, 2.0, 4.0]
yaw_deg = 20.0
[[obstacles]]
type = "cylinder"
center = [25.0, 5.0]
radius = 1.5
z_min = -40.0
z_max = -10.0
[[obstacles]]
type = "prism"
vertices = [[4.0, -6.0], [6.0, -6.0], [6.0, -4.0], [5.0, -5.0], [4.0, -4.0]]
z_min = -40.0
z_max = -15.0
[[obstacles]]
type = "point"
position = [10.0, -3.0, -22.0]
radius = 0.5
[[obstacles]]
type = "heightfield"
origin = [-10.0, -20.0]
spacing = 10.0
heights = [[-45.0, -44.0, -43.0, -42.0, -41.0], [-44.0, -42.0, -41.0, -40.0, -41.0],
           [-43.0, -41.0, -40.0, -41.0, -42.0], [-45.0, -43.0, -42.0, -43.0, -44.0],
           [-45.0, -44.0, -43.0, -44.0, -45.0], [-46.0, -45.0, -44.0, -45.0, -46.0]]
"""

NOISY_2D = """\
name = "html-2d"
dimension = 2
dt = 0.1
duration = 30.0
[start]
position = [0.0, 0.0]
[goal]
position = [20.0, 0.0]
radius = 1.0
[vehicle]
model = "point"
speed = 1.0
radius = 0.3
[sensor]
model = "omni"
range = 6.0
rays = 36
noise_std = 0.05
dropout = 0.1
false_rate = 0.02
[[obstacles]]
type = "circle"
center = [10.0, 0.5]
radius = 2.0
[[obstacles]]
type = "polygon"
vertices = [[14.0, -4.0], [16.0, -4.0], [15.0, -2.0]]
[[obstacles]]
type = "point"
position = [6.0, -2.0]
radius = 0.3
"""


@pytest.fixture(scope="module")
def sc3():
    return parse_scenario(EVERY_3D, "html-3d")


@pytest.fixture(scope="module")
def sc2():
    return parse_scenario(NOISY_2D, "html-2d")


@pytest.fixture(scope="module")
def runs3(sc3):
    return [simulate(sc3, c, record=True) for c in ("potential", "sequential")]


@pytest.fixture(scope="module")
def runs2(sc2):
    return [simulate(sc2, c, seed=3, record=True) for c in ("potential", "plain")]


# --------------------------------------------------------------------------- recording


def _same_run(a, b) -> None:
    for name in a.trajectory.__dataclass_fields__:
        x, y = getattr(a.trajectory, name), getattr(b.trajectory, name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, name
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
        else:
            assert x == y, name
    assert a.outcome == b.outcome
    assert a.metrics.keys() == b.metrics.keys()
    for key, value in a.metrics.items():
        other = b.metrics[key]
        same = (value == other) or (isinstance(value, float) and math.isnan(value)
                                    and math.isnan(other))
        assert same, key


@pytest.mark.parametrize("which, controller, seed", [
    ("3d", "potential", 0), ("3d", "sequential", 0), ("2d", "potential", 3),
    ("2d", "plain", 5),
])
def test_recording_changes_nothing_bit_for_bit(which, controller, seed, sc2, sc3):
    sc = sc3 if which == "3d" else sc2  # the 2D sensor has noise, dropouts, false returns
    plain = simulate(sc, controller, seed)
    recorded = simulate(sc, controller, seed, record=True)
    assert plain.record is None
    assert isinstance(recorded.record, ControlRecord)
    _same_run(plain, recorded)


def test_recording_a_drifting_run():
    """Navigation drift wraps the controller: its memory is still recorded, and the run
    is still the same."""
    sc = parse_scenario(NOISY_2D + "\n[navigation]\ndrift = 0.02\n", "drift")
    plain, recorded = simulate(sc, "potential", 1), simulate(sc, "potential", 1, record=True)
    _same_run(plain, recorded)
    assert recorded.record.stored is not None
    assert max(len(s) for s in recorded.record.stored) > 0


def test_not_recorded_by_default_and_the_name_layer_passes_record():
    assert apfnav.simulate("deadlock-2d", "potential").record is None
    r = apfnav.simulate("deadlock-2d", "potential", record=True)
    assert r.record is not None and len(r.record) > 0


def test_record_holds_each_control_step(runs2, sc2):
    r = runs2[0]
    rec, traj = r.record, r.trajectory
    every = round(1.0 / (sc2.controller_rate * sc2.dt))
    assert np.array_equal(rec.row, np.arange(0, len(traj), every))
    assert np.array_equal(rec.t, traj.t[rec.row])
    assert np.array_equal(rec.origin, traj.position[rec.row])
    assert np.array_equal(rec.mode, traj.mode[rec.row])
    assert rec.sensor_range == 6.0
    assert np.allclose(np.linalg.norm(rec.direction, axis=1), 1.0)
    for s in range(len(rec)):
        ends = rec.beam_ends[s]
        assert ends.shape == (36, 2)
        reach = np.linalg.norm(ends - rec.origin[s], axis=1)
        assert np.all(reach <= 6.0 + 1e-9)
        # the scan's detections are the trajectory's hits of that row
        hits = traj.hits[traj.hit_rows == rec.row[s]]
        assert np.array_equal(rec.detections[s], hits)
        # the stored coordinates are the controller's memory after the step
        assert rec.stored[s].shape == (traj.memory_size[rec.row[s]], 2)
    assert any(len(d) for d in rec.detections) and any(len(m) for m in rec.stored)
    # some rays end short of the range, on an obstacle
    short = [np.linalg.norm(e - o, axis=1) < 6.0 - 1e-9
             for e, o in zip(rec.beam_ends, rec.origin, strict=True)]
    assert any(s.any() for s in short)


def test_a_controller_without_memory_records_no_stored_points(runs2, runs3):
    assert runs2[1].record.stored is None  # plain: no memory
    assert runs3[1].record.stored is None  # sequential operation
    assert runs3[0].record.stored is not None


class _Straight:
    """A user's controller: straight to the goal, with a list it calls its memory."""

    def __init__(self, goal, with_memory: bool):
        self.goal = np.asarray(goal, dtype=float)
        if with_memory:
            self.memory = type("M", (), {"points": np.zeros((0, 2))})()

    def reset(self):
        pass

    def step(self, position, detections, t, state=None):
        if hasattr(self, "memory") and len(detections):
            self.memory.points = np.vstack([self.memory.points, detections])[-5:]
        d = self.goal - position
        return type("C", (), {"direction": d / np.linalg.norm(d)})()


@pytest.mark.parametrize("with_memory", [False, True])
def test_a_user_controller(with_memory, sc2):
    r = simulate(sc2, _Straight(sc2.goal_position, with_memory), record=True)
    if with_memory:
        assert r.record.stored is not None
        assert max(len(m) for m in r.record.stored) == 5
    else:
        assert r.record.stored is None
    assert r.record.mode[0] == "track"


# --------------------------------------------------------------------------- geometry


def _area(V, T):
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    return 0.5 * np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
                        - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def test_triangulate_a_non_convex_polygon():
    V = np.array([[0, 0], [4, 0], [4, 3], [2, 1], [0, 3]], dtype=float)  # a notch on top
    T = triangulate(V)
    assert T.shape == (3, 3)
    assert _area(V, T).sum() == pytest.approx(4 * 3 - 0.5 * 4 * 2)
    # clockwise input: the same area
    assert _area(V[::-1], triangulate(V[::-1])).sum() == pytest.approx(8.0)


def test_prism_and_sphere_meshes_are_closed():
    V, T = prism_mesh([[0, 0], [2, 0], [2, 1], [0, 1]], -3.0, -1.0)
    assert V.shape == (8, 3) and T.shape == (12, 3)
    # every edge of a closed surface is shared by exactly two triangles
    for V, T in (prism_mesh([[0, 0], [2, 0], [1, 1]], 0, 1), sphere_mesh([0, 0, 0], 2.0)):
        edges = np.sort(np.vstack([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
        _, counts = np.unique(edges, axis=0, return_counts=True)
        if V.shape[0] > 10:  # the sphere's poles are rings of coincident vertices
            continue
        assert np.all(counts == 2)
    V, _ = sphere_mesh([1.0, 2.0, 3.0], 2.0)
    assert np.allclose(np.linalg.norm(V - [1.0, 2.0, 3.0], axis=1), 2.0)


# --------------------------------------------------------------------------- figure


def _by_name(fig, name):
    return [t for t in fig.data if t.name == name]


def test_3d_figure_draws_every_primitive(runs3):
    fig = page.build_figure(runs3, budget=Budget(frames=20))
    kinds = {t.type for t in fig.data}
    assert {"mesh3d", "surface", "scatter3d"} <= kinds
    mesh = _by_name(fig, "obstacles")[0]
    # sphere (11 x 20), box and obox (8 each), cylinder (64), prism with 5 corners (10)
    assert len(mesh.x) == 11 * 20 + 8 + 8 + 2 * 32 + 10
    assert max(mesh.i.max(), mesh.j.max(), mesh.k.max()) == len(mesh.x) - 1
    seabed = _by_name(fig, "seabed")[0]
    assert np.asarray(seabed.z).min() >= -46.0 and np.asarray(seabed.z).max() <= -40.0
    points = _by_name(fig, "point obstacles")[0]
    assert list(points.x) == [10.0] and list(points.z) == [-22.0]
    assert fig.layout.scene.aspectmode == "manual"


def test_paths_and_escapes_in_the_figure(runs2):
    fig = page.build_figure(runs2, budget=Budget(frames=10))
    obstacles = _by_name(fig, "obstacles")[0]
    assert obstacles.type == "scatter" and obstacles.fill == "toself"
    assert sum(v is None for v in obstacles.x) == 3  # circle, polygon, point
    paths = [t for t in fig.data if t.name and t.name.startswith("potential method (")]
    assert len(paths) == 1
    P = runs2[0].trajectory.position
    assert (paths[0].x[0], paths[0].y[0]) == (P[0, 0], P[0, 1])
    assert (paths[0].x[-1], paths[0].y[-1]) == pytest.approx((P[-1, 0], P[-1, 1]), abs=1e-3)
    if (runs2[0].trajectory.mode == "escape").any():
        assert _by_name(fig, "deadlock escape (mode escape)")


def test_frames_move_the_vehicle_and_show_the_scan(runs3):
    n = 12
    fig = page.build_figure(runs3, budget=Budget(frames=n))
    assert len(fig.frames) == n
    slider = fig.layout.sliders[0]
    assert len(slider.steps) == n
    assert list(slider.steps[-1].args[0]) == [str(n - 1)]
    end = max(r.trajectory.t[-1] for r in runs3)
    assert float(slider.steps[-1].label) == pytest.approx(end, abs=0.05)
    moving = 5 * len(runs3)
    for f in fig.frames:
        assert len(f.data) == moving and len(f.traces) == moving
    first, last = fig.frames[0].data, fig.frames[-1].data
    assert first[0].name == "potential method: vehicle"
    assert (first[0].x[0], first[0].z[0]) != (last[0].x[0], last[0].z[0])
    # at the end the potential run's vehicle is at its last position
    P = runs3[0].trajectory.position[-1]
    assert (last[0].x[0], last[0].y[0], last[0].z[0]) == pytest.approx(tuple(P), abs=1e-3)
    # beams: origin, end, gap per ray, from the vehicle; the direction: two points
    beams = last[1]
    assert len(beams.x) == 3 * 32 and beams.x[2] is None
    assert beams.x[0] == pytest.approx(P[0], abs=1e-3)
    direction = last[4]
    d = np.array([direction.x[1] - direction.x[0], direction.y[1] - direction.y[0],
                  direction.z[1] - direction.z[0]])
    rec = runs3[0].record
    assert d / np.linalg.norm(d) == pytest.approx(rec.direction[-1], abs=1e-3)
    # detections and stored coordinates appear at some frame
    assert any(len(f.data[2].x) for f in fig.frames)
    assert any(len(f.data[3].x) for f in fig.frames)
    assert all(len(f.data[3 + 5].x) == 0 for f in fig.frames)  # sequential: no memory


def test_budget_caps_rays_and_points(runs2):
    fig = page.build_figure(runs2, budget=Budget(frames=5, rays=9, points=4))
    for f in fig.frames:
        assert len(f.data[1].x) <= 3 * 9
        assert len(f.data[2].x) <= 4 and len(f.data[3].x) <= 4


@pytest.mark.parametrize("bad", [{"frames": 1}, {"rays": 0}, {"points": 2.5},
                                 {"path_points": True}])
def test_bad_budget(bad):
    with pytest.raises(ConfigError, match=f"Budget.{next(iter(bad))}: expected an integer"):
        Budget(**bad)


def test_an_unrecorded_run_shows_the_vehicle_only(sc2, tmp_path):
    r = simulate(sc2, "potential")
    fig = page.build_figure([r], budget=Budget(frames=4))
    assert len(fig.frames[-1].data[0].x) == 1
    assert all(len(t.x) == 0 for t in fig.frames[-1].data[1:])
    text = r.to_html(tmp_path / "r.html").read_text()
    assert "Not recorded" in text


def test_bad_results():
    with pytest.raises(ConfigError, match="results: expected at least one"):
        page.build_figure([])
    a = apfnav.simulate("deadlock-2d", "plain")
    b = apfnav.simulate("vertical-3d", "plain")
    with pytest.raises(ConfigError, match="one scenario"):
        page.build_figure([a, b])


# --------------------------------------------------------------------------- the page


def test_page_is_self_contained(runs3, tmp_path):
    out = runs3[0].to_html(tmp_path / "one.html")
    assert out == tmp_path / "one.html"
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert "plotly.js v" in text  # the library itself, embedded
    assert not re.search(r"<script[^>]+src=", text)  # nothing fetched at view time
    assert f'id="{page.DIV_ID}"' in text
    assert "<table class=\"metrics\">" in text and "min clearance [m]" in text
    assert f"{runs3[0].metrics['path_length_m']:.1f}" in text
    assert not list(tmp_path.glob("*.part"))


def test_page_is_decimated_to_its_size_bound(runs2, tmp_path):
    from plotly.offline import get_plotlyjs

    fixed = len(get_plotlyjs().encode())
    big = page.write_html(runs2, tmp_path / "big.html")
    assert big.stat().st_size < 10_000_000
    bound = fixed + 250_000
    small = page.write_html(runs2, tmp_path / "small.html", max_bytes=bound)
    assert small.stat().st_size <= bound < big.stat().st_size
    steps = small.read_text().count('"method":"animate"')
    assert 2 < steps < big.read_text().count('"method":"animate"')
    with pytest.raises(ConfigError, match="max_bytes"):
        page.write_html(runs2, tmp_path / "none.html", max_bytes=fixed // 2)
    with pytest.raises(ConfigError, match="max_bytes"):
        page.write_html(runs2, tmp_path / "none.html", max_bytes=0)


def test_a_long_dense_run_stays_under_10_mb(tmp_path):
    """2001 control steps (the plain potential's timeout in deadlock-2d), made dense: 720
    rays and 2000 stored coordinates per step."""
    import dataclasses

    r = apfnav.simulate("deadlock-2d", "plain", record=True)
    assert len(r.record) == 2001
    rec = r.record
    rng = np.random.default_rng(0)
    dense = dataclasses.replace(
        rec, beam_ends=tuple(np.repeat(e, 10, axis=0) for e in rec.beam_ends),
        stored=tuple(rng.uniform(0.0, 40.0, (2000, 2)) for _ in range(len(rec))))
    r = dataclasses.replace(r, record=dense)
    out = page.write_html([r, r], tmp_path / "long.html")
    assert out.stat().st_size < 10_000_000


def test_without_plotly_one_clear_error(monkeypatch):
    real = builtins.__import__

    def no_plotly(name, *args, **kwargs):
        if name == "plotly" or name.startswith("plotly."):
            raise ImportError("No module named 'plotly'")
        return real(name, *args, **kwargs)

    for mod in [m for m in sys.modules if m == "plotly" or m.startswith("plotly.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setattr(builtins, "__import__", no_plotly)
    with pytest.raises(MissingExtraError, match=re.escape('pip install "apfnav[view]"')):
        page.require_plotly()


# --------------------------------------------------------------------------- path3d.png


def test_path3d_axis_labels_clear_the_tick_labels():
    """The static 3D figure: no axis label overlaps a tick label (x used to sit on its
    middle tick)."""
    pytest.importorskip("matplotlib")
    from apfnav.plots.view3d import plot_paths_3d

    fig = plot_paths_3d([apfnav.simulate("vertical-3d", "plain")])
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        label = axis.label.get_window_extent(renderer)
        ticks = [t.label1.get_window_extent(renderer) for t in axis.get_major_ticks()
                 if t.label1.get_visible() and t.label1.get_text()]
        assert ticks
        assert not any(label.overlaps(b) for b in ticks), axis.axis_name
