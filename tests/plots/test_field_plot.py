"""The potential-field figure (Figure 1) for a 2D scenario and a 3D slice."""

from __future__ import annotations

import numpy as np
import pytest

import apfnav
from apfnav.errors import InputError
from apfnav.plots.field import (
    check_slice_z,
    field_setup,
    outline_points,
    plot_field,
    slice_range,
)
from apfnav.sim.world import Circle, Cylinder, Heightfield, World

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def deadlock():
    return apfnav.simulate("deadlock-2d", "potential")


def test_field_2d_png(deadlock, tmp_path):
    out = tmp_path / "f.png"
    fig = plot_field(deadlock.scenario, out, result=deadlock, resolution=60, arrows=12,
                     dpi=40)
    assert out.read_bytes()[:8] == PNG
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    assert ax.get_aspect() == 1.0
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(t.startswith("moving direction -grad P") for t in labels)
    assert any(t.startswith("obstacle coordinates") for t in labels)
    assert any(t.startswith("potential method") for t in labels)


def test_field_3d_slice_simulates_a_path(tmp_path):
    out = tmp_path / "f3.png"
    fig = plot_field("horizontal-3d", out, resolution=50, arrows=10, dpi=40)
    assert out.read_bytes()[:8] == PNG
    title = fig.axes[0].get_title()
    assert "z = -40 m" in title
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "obstacle cross-section at z = -40 m" in labels


def test_outline_points_lie_on_the_outline():
    world = World((Circle([0.0, 0.0], 2.0),), 2)
    pts = outline_points(world, (-5.0, 5.0), (-5.0, 5.0), spacing=0.25)
    r = np.hypot(pts[:, 0], pts[:, 1])
    assert np.allclose(r, 2.0, atol=0.03)
    assert abs(pts.shape[0] - 2 * np.pi * 2.0 / 0.25) <= 2


def test_outline_points_of_a_3d_slice():
    world = World((Cylinder([0.0, 0.0], 1.0, -10.0, 0.0),
                   Heightfield([-20.0, -20.0], 10.0, np.full((5, 5), -30.0))), 3)
    at = outline_points(world, (-3.0, 3.0), (-3.0, 3.0), 0.1, z=-5.0, cells=120)
    assert np.allclose(np.hypot(at[:, 0], at[:, 1]), 1.0, atol=0.05)
    assert outline_points(world, (-3.0, 3.0), (-3.0, 3.0), 0.1, z=5.0,
                          cells=60).shape == (0, 2)


def test_field_setup_weights_are_positive():
    s = field_setup(apfnav.load_scenario("deadlock-2d"))
    assert s["w_o"] > 0 and s["w_d"] > 0 and s["spacing"] > 0


def test_field_of_an_empty_world(tmp_path):
    path = tmp_path / "empty.toml"
    path.write_text("""\
name = "empty"
dimension = 2
dt = 0.1
duration = 30.0
[start]
position = [0.0, 0.0]
[goal]
position = [10.0, 0.0]
[vehicle]
model = "point"
speed = 1.0
[sensor]
model = "omni"
range = 5.0
""")
    plot_field(str(path), tmp_path / "e.png", resolution=40, arrows=8, dpi=40)
    assert (tmp_path / "e.png").read_bytes()[:8] == PNG


def test_slice_range_spans_start_goal_and_obstacles_plus_the_sensor_range():
    sc = apfnav.load_scenario("vertical-3d")  # seabed -60 .. ridge crest -35, sonar 30 m
    assert slice_range(sc) == pytest.approx((-90.0, -5.0))


@pytest.mark.parametrize("z, words", [
    (float("nan"), "finite"), (float("inf"), "finite"), ("deep", "expected a height"),
    (-91.0, "expected a height in [-90, -5] m"), (0.0, "got z = 0 m"),
])
def test_check_slice_z_rejects_bad_heights_before_simulating(z, words):
    sc = apfnav.load_scenario("vertical-3d")
    with pytest.raises(InputError, match="^z: ") as err:
        check_slice_z(sc, z)
    assert words in str(err.value)
    assert check_slice_z(sc, "-40") == -40.0 and check_slice_z(sc, None) is None


def test_plot_field_refuses_z_for_a_2d_scenario(deadlock, tmp_path):
    with pytest.raises(InputError, match="not applicable to the 2D scenario"):
        plot_field(deadlock.scenario, tmp_path / "f.png", result=deadlock, z=0.0)
    assert not (tmp_path / "f.png").exists()
