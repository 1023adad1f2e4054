"""The design rules for a sparse beam sonar (the paper's three beams): the balance
distance's floor for an agile turner and the memory capacity of the beams' tracks."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from apfnav.control.design import FREE_CONSTANTS, design
from apfnav.control.feasibility import DEFAULT_SIDESTEP
from apfnav.control.memory import ObstacleMemory
from apfnav.control.profiles import SensorProfile, VehicleProfile

# the MSS REMUS 100 (R 20.8 m) and Prestero's (R 4.0 m), as identified in the simulator
REMUS = VehicleProfile(speed=1.5, speed_range=(1.2, 2.5), turn_radius=20.8,
                       nomoto_time_constant=1.4, heading_lag=1.7, overshoot=0.0,
                       hull_radius=0.5, dimension=3, can_stop=False, can_turn_on_spot=False,
                       max_pitch=math.radians(21.0), max_climb_rate=0.5)
PRESTERO = dataclasses.replace(REMUS, turn_radius=3.98, heading_lag=0.93,
                               nomoto_time_constant=0.8)
BEAMS = SensorProfile.paper_beams(30.0)


def balance(values) -> float:
    """The balance distance sqrt(w_o / w_d) x reaction_distance, m."""
    return math.sqrt(values["w_o"] / values["w_d"]) * values["reaction_distance"]


def test_an_agile_turner_balances_one_return_at_the_sidestep_plus_hull():
    d = design(PRESTERO, BEAMS)
    floor = FREE_CONSTANTS["balance_floor_sidesteps"] * (DEFAULT_SIDESTEP + 0.5)
    fraction = FREE_CONSTANTS["balance_fraction"] * (3.98 + 1.5 * 0.93)
    assert fraction < floor  # the floor binds for this vehicle
    assert balance(d.values) == pytest.approx(floor)
    assert "sidestep" in d.reasons["w_o"]
    # the reaction distance is still R + L: only the weight changes
    assert d.values["reaction_distance"] == pytest.approx(3.98 + 1.5 * 0.93)


def test_the_floor_leaves_a_wide_turner_alone():
    d = design(REMUS, BEAMS)
    assert balance(d.values) == pytest.approx(
        FREE_CONSTANTS["balance_fraction"] * (20.8 + 1.5 * 1.7))
    assert "sidestep" not in d.reasons["w_o"]


def test_the_floor_is_a_free_constant():
    d = design(PRESTERO, BEAMS, constants={"balance_floor_sidesteps": 2.0})
    assert balance(d.values) == pytest.approx(2.0 * (DEFAULT_SIDESTEP + 0.5))


def test_a_turner_that_descends_the_gradient_with_beams_keeps_their_tracks():
    for vehicle in (REMUS, PRESTERO):
        d = design(vehicle, BEAMS)
        v = d.values
        assert v["descent"] == "gradient"
        span = v["influence_distance"] + v["forget_distance"]
        assert v["capacity"] == math.ceil(3 * span / v["merge_distance"])
        assert v["capacity"] > 64  # more than the default, which a wall fills


def test_the_designed_capacity_holds_three_tracks_along_a_wall():
    """Three beams sweeping a wall over the influence plus forget distance, one return per
    merge distance each: every return stays stored (the default 64 drops most)."""
    d = design(PRESTERO, BEAMS)
    v = d.values
    span = v["influence_distance"] + v["forget_distance"]
    n = int(span / v["merge_distance"])
    xs = np.arange(n) * v["merge_distance"]
    kept = {}
    for cap in (v["capacity"], 64):
        mem = ObstacleMemory(capacity=cap, merge_distance=v["merge_distance"],
                             forget_distance=v["forget_distance"], dimension=3,
                             use_jit=False)
        for i, x in enumerate(xs):
            scan = np.array([[x, 5.0, 0.0], [x, -5.0, -3.0], [x, 0.0, -6.0]])
            mem.add(scan, 0.1 * i, np.array([x - 10.0, 0.0, 0.0]),
                    np.array([x + 100.0, 0.0, 0.0]))
        kept[cap] = len(mem)
    assert kept[v["capacity"]] == 3 * n
    assert kept[64] == 64


def test_no_beam_capacity_for_a_vehicle_that_turns_on_the_spot():
    point = VehicleProfile(speed=1.0, speed_range=(0.0, 1.0), turn_radius=0.0,
                           nomoto_time_constant=0.0, heading_lag=0.0, overshoot=0.0,
                           hull_radius=0.3, dimension=3, can_stop=True,
                           can_turn_on_spot=True, max_climb_rate=0.5)
    assert "capacity" not in design(point, BEAMS).values


def test_an_agile_turner_counts_what_lies_off_its_path_as_a_spot_vehicle_does():
    d = design(PRESTERO, BEAMS)
    assert d.values["path_halfwidth"] == pytest.approx(0.5 * 30.0)  # the paper's 0.5 S
    assert "agile" in d.reasons["path_halfwidth"]
    wide = design(REMUS, BEAMS)
    d_w = wide.feasibility.wall_distance
    assert wide.values["path_halfwidth"] == pytest.approx(
        FREE_CONSTANTS["path_fraction"] * d_w)


def test_the_reachable_descent_keeps_the_turners_balance_and_path():
    """The floor and the agile path rule are the gradient descent's: with the
    forward-looking fan the reachable descent scores paths against the clearance."""
    d = design(PRESTERO, SensorProfile.forward_looking(30.0))
    assert d.values["descent"] == "reachable"
    assert balance(d.values) == pytest.approx(
        FREE_CONSTANTS["balance_fraction"] * (3.98 + 1.5 * 0.93))
    assert d.values["path_halfwidth"] == pytest.approx(
        FREE_CONSTANTS["path_fraction"] * d.feasibility.wall_distance)
