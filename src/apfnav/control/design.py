"""A controller parameter set designed from the vehicle's and the sensor's facts.

The paper's future work: "a weighting coefficients design method in consideration of the
detection range of the sensor and the dynamic characteristics of the robot".
:func:`design` takes a :class:`~apfnav.control.profiles.VehicleProfile` (measured by
:func:`apfnav.sim.identify.identify` or written from a data sheet) and a
:class:`~apfnav.control.profiles.SensorProfile` and returns a :class:`Design`: a
:class:`~apfnav.control.config.ControllerConfig`, the designed values, one reason per
value, the geometric feasibility (:mod:`apfnav.control.feasibility`) and its warnings.

The design is the default of every simulated scenario
(:func:`apfnav.sim.designed.scenario_design`: the vehicle identified in the simulator);
a ``[controller]`` table's keys override it. Its free constants are in
:data:`FREE_CONSTANTS`, each with where its value comes from (seeded from apfnav 0.1's
sets, or fitted on named training worlds). The derivation is in ``docs/design.md``.
Units: m, s, m/s, rad.

Notation: ``v`` cruise speed, ``R`` tightest turning radius, ``L = v * lag`` the lag run,
``h`` the hull radius, ``S`` the sensor range, ``D_w`` the distance needed to turn away
from a wall across the track (``L + R + h``; ``L + h`` for a vehicle that stops or turns
on the spot). "Turner": a vehicle that cannot turn on the spot (``R > 0``); "spot": one
that can.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from apfnav.control.config import (
    DERIVED_FROM_SENSOR_RANGE,
    ControllerConfig,
    ResolvedConfig,
    nested_table,
)
from apfnav.control.feasibility import (
    Feasibility,
    climb_angle,
    feasibility,
    level_spacing,
    view_capacity,
)
from apfnav.control.profiles import SensorProfile, VehicleProfile
from apfnav.errors import ConfigError, unknown_names

__all__ = ["FREE_CONSTANTS", "Design", "design"]

FREE_CONSTANTS: Mapping[str, float] = MappingProxyType({
    # Balance distance of one stored coordinate (where its push equals the far goal's
    # pull) as a fraction of a turner's reaction distance R + L. Seeded from apfnav 0.1's
    # AUV set: sqrt(0.3) * 20.8 m = 11.39 m, over R + L = 20.8 + 2.51 m of the REMUS profile.
    "balance_fraction": 0.489,
    # Floor of a turner's balance distance, in (sidestep offset + h): a return is a point
    # of a body the sensor did not see across (DEFAULT_SIDESTEP, 4 m: the obstacle edge
    # the sidestep figure steps aside from), so one coordinate's push must balance the
    # goal's pull before the hull reaches that body. Binds only where c_b (R + L) is
    # smaller: Prestero's REMUS (R 4.0 m: b 2.63 m -> 4.5 m), not the MSS REMUS (11.4 m).
    # Fitted on the Prestero REMUS with the paper's beams, generator blocks 980-983
    # (sphere_forest 15, pillar_field 15, seabed_ridges 10, wall_3d 15 worlds): collisions
    # of 55 by balance distance 2.63 m (none) 18, 3.8 m 7, 4.5 m (1.0) 7, 5.4 m 6,
    # 7.6 m 6, 10.7 m 7; held out (blocks 984-987, 55 worlds): none 23 (20 control
    # failures), 1.0 -> 11 (7). A larger floor on the speed and current variants (block
    # 988, 120 worlds, with the agile path rule): 1.0 -> 6 collisions, 5 timeouts; 1.5 ->
    # 4, 14; 2.0 -> 6, 13. Where the floor binds (an agile turner) path_halfwidth is the
    # paper's 0.5 S, as for a vehicle that turns on the spot (no new constant): blocks
    # 980-983, with the floor, path_halfwidth 1.47 m (0.25 D_w) 6 collisions (4 control
    # failures), 4.5 m 5, 6 m 7, 9 m 2, 13.5 m 1, 15 m (0.5 S) 1 (0), 20 m 2, 1000 m 4;
    # held out 984-987: 1.47 m 8 (4), 15 m 2 (0). The MSS REMUS (floor not binding) was
    # indifferent to path_halfwidth on 90 worlds (blocks 990-993: 5.95 m 29, 9 m 31,
    # 13.5 m 30, 15 m 32 collisions), so its rule is kept.
    "balance_floor_sidesteps": 1.0,
    # braking_factor of a vehicle that cannot stop: the fraction of a braking push kept
    # (the rest steers). Seeded from apfnav 0.1's AUV set (REMUS, minimum speed 1.2 m/s): 0.6.
    "braking_no_stop": 0.6,
    # near_goal_distance of a vehicle that cannot stop, in turning radii: inside it the
    # goal's pull grows so the vehicle does not graze past and loop back. Preset `auv`:
    # 40 m, "about two turn radii" of 20.8 m.
    "near_goal_turns": 2.0,
    # path_halfwidth of a turner as a fraction of D_w: obstacles this far off the line to
    # the goal count half. Preset `auv`: 6 m over D_w = 23.8 m of the REMUS profile.
    "path_fraction": 0.25,
    # The escape_duration cap lets this many escapes in a row (each escape_growth times
    # longer) run their full distance. Seeded from the default 30 s of preset
    # `point-robot` (4 m, doubling, 1 m/s: the 4th escape needs 32 s).
    "escape_repeats": 4.0,
    # escape_growth of a vehicle that stops and turns on the spot: apfnav 0.1's point-robot set's
    # doubling (the standard search for an unknown distance). A turner keeps the
    # default 1.5, on which the 0.1 AUV set was chosen.
    "escape_growth_spot": 2.0,
    # deadlock_window is at least the time to run this many sensor ranges at cruise
    # speed. Seeded from the 0.1 point-robot set: 10 s at 1 m/s with an 8 m sensor.
    "window_ranges": 1.25,
    # Speed control (a vehicle that can stop and has a heading lag): full speed needs this
    # many times D_w of free way ahead (speed_clearance; slow_clearance is D_w itself).
    # Seeded near the 0.1 BARN clutter set (1.5 m for the unicycle's D_w = 0.69 m).
    "speed_clearance_factor": 2.0,
    # Smallest commanded speed fraction of a vehicle that can stop (preset
    # 0.1 clutter set: 0.02); a vehicle that cannot stop gets its lowest speed / cruise.
    "min_speed_stop": 0.02,
    # Memory scales with the reachable descent (a turner whose sensor sees where its
    # avoiding turn goes): merge_distance in hull radii and forget_distance in sensor
    # ranges. Fitted on benchmarks/suites/design-training-fls.toml (block seeds 900-902,
    # REMUS 100 with the forward-looking sonar, 65 worlds): 3 h and 0.5 S -> 65/65
    # arrived, none collided; 2 h and D_w (the gradient descent's rule) -> 63/65, 2
    # collided. Weak evidence (two worlds), the best there was.
    "reach_merge_hulls": 3.0,
    "reach_forget_ranges": 0.5,
    # --- the scan rule: a vehicle that stops and turns on the spot with a dense planar
    # scan (_scan_rule). Chosen on the training worlds of
    # benchmarks/suites/design-training-2d.toml (generator blocks 910-913: the BARN-class
    # unicycle and LiDAR through random circles and polygons, 40 worlds), never on BARN:
    # each value below is the best of the one-at-a-time sweep given (arrivals of 40);
    # none of the alternatives did better than 33/40.
    # merge_distance in hull radii: a stored coordinate is off the surface it stands for
    # by at most this, so a passage keeps its width to within a fraction of the hull.
    # Training: 0.35 -> 31, 0.5 -> 33, 0.7 -> 33 (kept the finer).
    "scan_merge_hulls": 0.5,
    # Balance clearance in hull radii: an obstacle as wide as the hull (2h / merge_distance
    # coordinates) pushes as hard as the far goal pulls at this hull clearance.
    # Training: 0.7 -> 28, 1.0 -> 33, 1.4 -> 32 and a collision.
    "scan_balance_hulls": 1.0,
    # influence_distance in turn-away distances D_w = L + h (the paper's 1.5, of the
    # sensor range there, applied to the distance the vehicle needs to stop and turn).
    # Training: 1.25 -> 28, 1.5 -> 33, 2.0 -> 32.
    "scan_influence_walls": 1.5,
    # forget_distance in influence distances: a passed coordinate is kept until the
    # vehicle is this many influences beyond it. Training: 2 -> 33, 4 -> 32, 8 -> 32.
    "scan_forget_influences": 2.0,
    # deadlock_window: the time to go this many times round an obstacle at the influence
    # distance (2 pi x influence / v each), plus the heading lag.
    # Training: 0.7 -> 32, 1.0 -> 33, 1.5 -> 30.
    "scan_window_turns": 1.0,
    # --- faults: a sensor's false echoes (SensorProfile.false_rate) make stored
    # coordinates confirm: confirm_hits = 2 + floor(F / this), F = ray_count x false_rate
    # the false echoes a scan returns (the chance echoes that fall on one stored false
    # echo during its life grow in proportion to F, so must the hits that tell a real
    # obstacle from them). Fitted on training worlds of generator blocks 940
    # (random_circles) and 941 (random_polygons), 40 each, the point robot with 72 rays
    # and 1 % false echoes (F = 0.72), never on a shipped suite (docs/reliability.md,
    # "Design rules for faults"): arrived of 80 with confirm 2: 28, 3: 78, 4: 76, 6, 8
    # and 12: 80 (no collision). 0.15 gives 6, the least that arrived everywhere (an
    # all-round profile counts 64 rays, F = 0.64: 0.064 to 0.16 give 6 to 12); the three
    # beams at 1 % (F = 0.03) keep 2 (80 3D worlds: confirm 2 -> 46 arrived, 3 -> 46).
    "confirm_false_echoes": 0.15,
    # A noisy range (SensorProfile.noise_std, m): merge_distance is at least this many
    # standard deviations, so one surface's scattered returns merge into one averaged
    # coordinate, but at most merge_noise_hulls hull radii (a coarser memory puts its
    # coordinates that far off the surface and closes passages). Fitted on the training
    # worlds above (blocks 940-941, 80 worlds, the point robot, h = 0.3 m, whose
    # noise-free merge is 2h = 0.6 m). 0.5 m noise, arrived of 80 with merge 0.6 m: 76
    # (4 collisions), 1.0 m (2 sd): 79, 1.5 m: 79 (none); kept the finer. 2 m noise:
    # merge 0.6: 42 (17 collisions), 1.0: 55 (4), 1.5 (5 h): 71 (5), 2.5: 65 (15), 4.0
    # (2 sd): 52 (26). (A reaction distance grown by the noise did worse: 1.3 m -> 60 of
    # 80 at 0.5 m.) Untrained for other vehicles (the AUV: merge 2.5 m at 2 m noise).
    "merge_noise_stds": 2.0,
    "merge_noise_hulls": 5.0,
})
"""The free constants of the method, name -> value (dimensionless): each comment says
whether it is seeded from an apfnav 0.1 set or fitted on training worlds, and which.
Everything else follows from the profiles, or is the paper's default fraction of the sensor range
(:data:`~apfnav.control.config.DERIVED_FROM_SENSOR_RANGE`) where no vehicle fact bears on
a length."""

_ORDER = ("sensor_range", "reaction_distance", "w_o", "w_d", "influence_distance",
          "near_goal_distance", "approach_distance", "approach_gain", "braking_factor",
          "path_halfwidth", "merge_distance", "forget_distance", "pin_radius", "confirm_hits",
          "deadlock_window", "min_progress", "escape_distance", "escape_growth",
          "escape_duration", "body_radius", "descent", "reach_horizon", "reach_delay",
          "reach_clearance", "reach_carry_turn", "reach_truncate", "reach_path_model",
          "reach_climb_deg",
          "speed_clearance",
          "slow_clearance", "min_speed", "repulsion_law", "capacity", "memory_relevance",
          "lookahead")


@dataclass(frozen=True)
class Design:
    """A designed parameter set (:func:`design`).

    Attributes:
        config: the :class:`~apfnav.control.config.ControllerConfig` (defaults plus
            :attr:`values`).
        values: the designed fields, flat :class:`ControllerConfig` names -> value (what
            ``apfnav.simulate(..., overrides=...)`` takes).
        reasons: one short reason per designed field, with the formula or fact it came
            from.
        feasibility: the geometric figures (:func:`~apfnav.control.feasibility.feasibility`).
        warnings: the feasibility's warnings and the design's own.
        vehicle: the vehicle profile designed for.
        sensor: the sensor profile designed for.
    """

    config: ControllerConfig
    values: Mapping[str, Any]
    reasons: Mapping[str, str]
    feasibility: Feasibility
    warnings: tuple[str, ...]
    vehicle: VehicleProfile
    sensor: SensorProfile

    def resolved(self) -> ResolvedConfig:
        """The configuration with its derived lengths filled in."""
        return self.config.resolved()

    def table(self) -> str:
        """A printable text table: parameter, value, reason."""
        rows = [(name, _fmt(value), self.reasons[name]) for name, value in self.values.items()]
        w1 = max(len("parameter"), *(len(r[0]) for r in rows))
        w2 = max(len("value"), *(len(r[1]) for r in rows))
        lines = [f"{'parameter':<{w1}}  {'value':<{w2}}  reason",
                 f"{'-' * w1}  {'-' * w2}  {'-' * 6}"]
        lines += [f"{a:<{w1}}  {b:<{w2}}  {c}" for a, b, c in rows]
        return "\n".join(lines)

    def toml(self) -> str:
        """The ``[controller]`` table in the file form
        (:func:`~apfnav.control.config.nested_table`), values rounded to 4 significant
        digits."""
        table = nested_table({k: _round(v) for k, v in self.values.items()})
        head = ["[controller]"]
        subs = []
        for key, value in table.items():
            if isinstance(value, dict):
                inner = ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items())
                subs.append(f"{key} = {{ {inner} }}")
            else:
                head.append(f"{key} = {_toml_value(value)}")
        return "\n".join(head + subs) + "\n"


def design(vehicle: VehicleProfile, sensor: SensorProfile,
           constants: Mapping[str, float] | None = None) -> Design:
    """The parameter set designed for ``vehicle`` with ``sensor`` (module docstring,
    ``docs/design.md``). Deterministic; no simulation. ``constants`` replaces some of
    :data:`FREE_CONSTANTS` by name (an unknown name or a value that is not a finite
    positive number raises :class:`~apfnav.errors.ConfigError`)."""
    c = _constants(constants)
    feas = feasibility(vehicle, sensor)
    v, lag, r, h = vehicle.speed, vehicle.heading_lag, vehicle.turn_radius, vehicle.hull_radius
    big_l = vehicle.lag_distance
    s = sensor.range
    d_w = feas.wall_distance
    spot = vehicle.can_turn_on_spot
    f = DERIVED_FROM_SENSOR_RANGE
    vals: dict[str, Any] = {}
    why: dict[str, str] = {}

    def put(name: str, value: Any, reason: str) -> None:
        vals[name] = value
        why[name] = reason

    put("sensor_range", s, f"the sensor's range, {s:g} m")

    # descent: the reachable paths need a turner and a sensor that sees the water the
    # turn goes into, at the vehicle's depth
    wide = feas.looks_ahead and feas.level_azimuth + 1e-9 >= feas.turn_bearing
    reachable = (not spot) and wide
    # reaction distance and the obstacle weight
    floored = False  # the balance distance's floor binds (an agile turner)
    if spot:
        react = max(big_l + h, f["reaction_distance"] * s)
        put("reaction_distance", react,
            f"turns on the spot: max(L + h = {big_l + h:.2f} m, the paper's "
            f"{f['reaction_distance']:g} x S = {f['reaction_distance'] * s:.2f} m)")
        put("w_o", 1.0, "turns on the spot: one coordinate balances the goal's pull at the "
                        "reaction distance (w_o = 1, the paper's)")
    else:
        balance = c["balance_fraction"] * (r + big_l)
        # the floor: with the gradient descent only (the reachable descent scores paths
        # against the clearance, not one coordinate's balance)
        floor = 0.0 if reachable else c["balance_floor_sidesteps"] * (feas.sidestep_offset + h)
        floored = floor > balance
        balance = max(balance, floor)
        react = r if reachable else r + big_l
        if reachable:
            put("reaction_distance", react,
                f"turning radius R = {r:.2f} m (the reachable descent's arc radius; the lag "
                "run is reach_delay)")
        else:
            put("reaction_distance", react,
                f"R + L = {r:.2f} + {big_l:.2f} m (turning radius plus lag run; preset "
                "auv takes R alone, w_o makes up for it)")
        b_why = (f"{c['balance_floor_sidesteps']:g} x (sidestep {feas.sidestep_offset:g} m "
                 f"+ h) = {balance:.2f} m, above {c['balance_fraction']:g} x (R + L) = "
                 f"{c['balance_fraction'] * (r + big_l):.2f} m (a return stands for a body "
                 "the sensor did not see across)" if floored else
                 f"{c['balance_fraction']:g} x (R + L) = {balance:.2f} m")
        put("w_o", (balance / react) ** 2,
            f"(b / reaction_distance)^2, balance distance b = {b_why} (one coordinate's "
            "push equals the goal's pull)")
    put("w_d", 1.0, "the unit of the weights (w_o is in units of w_d)")
    # lengths of the field
    put("influence_distance", f["influence_distance"] * max(s, d_w),
        f"{f['influence_distance']:g} x max(S, D_w = {d_w:.2f} m): every coordinate seen "
        "or within the turn-away distance keeps pushing (Khatib's region of influence)")
    if vehicle.can_stop:
        put("near_goal_distance", f["near_goal_distance"] * s,
            f"can stop: the paper's {f['near_goal_distance']:g} x S")
    else:
        put("near_goal_distance", c["near_goal_turns"] * r,
            f"cannot stop: {c['near_goal_turns']:g} x R = {c['near_goal_turns']:g} x {r:.2f} m "
            "(the goal's pull grows inside it; no grazing past and looping back)")
    if vehicle.can_stop and spot:
        put("approach_gain", 0.0, "stops and turns at once: the rise would only steepen a "
                                  "gap's walls into a barrier (preset point-robot)")
    else:
        put("approach_gain", 1.0, "cannot stop or turn on the spot: the rise makes it turn "
                                  "away sooner (the default)")
        put("approach_distance", s, "the sensor range: weights rise as the vehicle closes "
                                    "on what it sees")
    if vehicle.can_stop:
        put("braking_factor", 1.0, "can stop: a braking push brakes it (the paper's field)")
    else:
        put("braking_factor", c["braking_no_stop"],
            f"cannot stop (lowest speed {vehicle.speed_range[0]:g} m/s): "
            f"{1 - c['braking_no_stop']:.0%} of a braking push steers instead")
    if spot:
        put("path_halfwidth", f["path_halfwidth"] * s,
            f"turns on the spot: the paper's {f['path_halfwidth']:g} x S")
    elif floored and f["path_halfwidth"] * s > c["path_fraction"] * d_w:
        put("path_halfwidth", f["path_halfwidth"] * s,
            f"agile (its balance distance is the sidestep floor, its turn is tighter than "
            f"the body a return stands for): the paper's {f['path_halfwidth']:g} x S, as a "
            f"vehicle that turns on the spot, not {c['path_fraction']:g} x D_w = "
            f"{c['path_fraction'] * d_w:.2f} m (an obstacle it steps aside from stays "
            "counted)")
    else:
        put("path_halfwidth", c["path_fraction"] * d_w,
            f"{c['path_fraction']:g} x D_w = {c['path_fraction']:g} x {d_w:.2f} m: an obstacle "
            "that far off the line to the goal is passed by a gentle turn")
    # memory
    if reachable:
        merge = c["reach_merge_hulls"] * h
        put("merge_distance", merge,
            f"reachable descent: {c['reach_merge_hulls']:g} x h = {merge:.2f} m (fitted on "
            "training worlds: the paths are scored against fewer, coarser points)")
        forget = c["reach_forget_ranges"] * s
        put("forget_distance", forget,
            f"reachable descent: {c['reach_forget_ranges']:g} x S = {forget:.2f} m (fitted "
            "on training worlds; the paths look ahead, the sensor sees what is there)")
        cap = view_capacity(sensor, merge)
        if cap is not None and cap > ControllerConfig().capacity:
            put("capacity", cap,
                f"reachable descent: {len(sensor.beams_deg)} beams x (max(1, (S g / merge)^2)"
                f" + 1) = {cap}: a surface across the whole view at the range, its returns "
                f"S g = {s * level_spacing(sensor):.2f} m apart, merged {merge:.2f} m apart, "
                "plus one scan (a full memory of pinned points drops what is seen next)")
    else:
        put("merge_distance", 2.0 * h, f"the hull's diameter 2h = {2 * h:.2f} m: the "
                                       "vehicle cannot pass between two points closer")
        put("forget_distance", max(d_w, f["forget_distance"] * s),
            f"max(D_w = {d_w:.2f} m, {f['forget_distance']:g} x S): a passed obstacle "
            "farther behind is seen again in time if the vehicle turns back")
    put("pin_radius", s, "the sensor range: what it sees is kept during an escape")
    if not reachable and not spot and sensor.kind == "beams" and sensor.beams_deg:
        n_beams = len(sensor.beams_deg)
        span = vals["influence_distance"] + vals["forget_distance"]
        cap = min(max(math.ceil(n_beams * span / vals["merge_distance"]), 64), 4096)
        put("capacity", cap,
            f"a beam sonar's returns lie along the tracks its {n_beams} beams sweep: "
            f"{n_beams} x (influence + forget = {span:.1f} m) / merge_distance = {cap} "
            "coordinates can push or wait to be forgotten, and all are kept (64, the "
            "default, fills along a wall, and a full memory drops what is nearer)")
    if sensor.false_rate > 0.0:
        per_scan = sensor.false_rate * sensor.ray_count
        hits = min(2 + math.floor(per_scan / c["confirm_false_echoes"]), 16)
        put("confirm_hits", hits,
            f"the sensor returns false echoes ({sensor.false_rate:.2%} of rays a scan, "
            f"{per_scan:.2g} a scan over {sensor.ray_count} rays): a stored coordinate "
            f"pushes once seen {hits} times (2, plus one per "
            f"{c['confirm_false_echoes']:g} false echoes a scan: a false echo is seldom "
            "seen again at the same place, but where a scan returns many, some fall "
            f"together by chance; a real obstacle costs up to {hits - 1} scan(s) more)")
    # deadlock and escape
    quarter = math.inf if spot else 0.5 * math.pi * r / v
    turn_time = 0.0 if spot else quarter + lag
    window = max(turn_time, c["window_ranges"] * s / v)
    put("deadlock_window", window,
        f"max(quarter turn + lag = {turn_time:.1f} s, {c['window_ranges']:g} x S / v = "
        f"{c['window_ranges'] * s / v:.1f} s)" if not spot else
        f"turns on the spot: {c['window_ranges']:g} x S / v = {window:.1f} s")
    put("min_progress", 2.0 * h, f"the hull's diameter {2 * h:.2f} m: moving less is "
                                 "standing still")
    esc = f["escape_distance"] * max(s, d_w)
    put("escape_distance", esc, f"{f['escape_distance']:g} x max(S, D_w): half a view "
                                "away, at least half the turn-away distance")
    growth = c["escape_growth_spot"] if (vehicle.can_stop and spot) else 1.5
    put("escape_growth", growth, "stops and turns on the spot: doubling (preset "
                                 "point-robot)" if growth != 1.5 else
        "the default 1.5 (preset auv's)")
    n = c["escape_repeats"]
    duration = esc * growth ** (n - 1.0) / v + turn_time
    put("escape_duration", duration,
        f"the {n:g}th escape in a row ({esc:.1f} x {growth:g}^{n - 1:g} m) at v"
        + ("" if spot else f", plus a quarter turn and the lag ({turn_time:.1f} s)"))
    put("body_radius", h, f"the hull radius, {h:g} m")
    # descent
    if reachable:
        put("descent", "reachable",
            f"turns on an arc and the sensor sees {feas.level_azimuth_deg:.0f} deg either "
            f"side at depth, past the turn's end at {feas.turn_bearing_deg:.0f} deg")
        put("reach_delay", big_l, f"the lag run L = v x lag = {big_l:.2f} m")
        put("reach_horizon", big_l + math.pi * r,
            f"L + half a turn, pi R = {math.pi * r:.1f} m")
        gap = level_spacing(sensor)
        margin = 0.5 * d_w * gap
        put("reach_clearance", h + big_l + margin,
            f"hull + lag run (the predicted path's error) + half the "
            f"{math.degrees(gap):.1f} deg between neighbouring beams at D_w = {d_w:.1f} m "
            f"({margin:.2f} m: a surface between two beams comes that much closer than "
            "any return)")
        put("reach_carry_turn", big_l > 0.0, "the lag run follows the turn the vehicle is "
                                             "in" if big_l > 0 else "no lag")
        put("reach_truncate", True, "no progress counted through an obstacle")
        gamma = climb_angle(vehicle)
        if gamma is not None and 0.0 < gamma < 0.5 * math.pi:
            horizon = big_l + math.pi * r
            plan = horizon <= s
            put("reach_path_model", "plan" if plan else "arc",
                (f"the paths (L + pi R = {horizon:.1f} m) lie within the sensor's "
                 f"{s:g} m: predicted as flown, a turn in plan and a separate climb" if plan
                 else f"the paths (L + pi R = {horizon:.1f} m) reach past the sensor's "
                      f"{s:g} m: one arc (docs/design.md, 'Path models')"))
            put("reach_climb_deg", math.degrees(gamma),
                f"the climb gamma = {math.degrees(gamma):.1f} deg (the smaller of max_pitch "
                "and asin(climb rate / v))" + ("" if plan else
                                               "; read only by reach_path_model = 'plan'"))
    else:
        why_not = ("turns on the spot" if spot else
                   f"the sensor sees only {feas.level_azimuth_deg:.0f} deg either side at "
                   f"depth, the turn ends {feas.turn_bearing_deg:.0f} deg off the track")
        put("descent", "gradient", f"eq. 4 (the paper's): {why_not}; the lookahead needs "
                                   "dense clutter, a world fact, not a vehicle's")
    # speed control: only where slowing shortens the lag run
    lowest = vehicle.speed_range[0] / v
    if vehicle.can_stop and big_l > 0.0:
        put("speed_clearance", c["speed_clearance_factor"] * d_w,
            f"{c['speed_clearance_factor']:g} x D_w free ahead for full speed (it can stop)")
        put("slow_clearance", d_w, "D_w of hull clearance ahead for full speed")
        put("min_speed", c["min_speed_stop"], "can stop: crawl while the way is open")
    else:
        reason = ("no heading lag: it turns at once, slowing gains nothing" if big_l == 0.0
                  else f"cannot slow below {lowest:.0%} of cruise: it would shorten the "
                       f"{d_w:.1f} m turn-away by {(1 - lowest) * big_l:.1f} m only")
        put("speed_clearance", 0.0, f"off: {reason}")
    scan = _dense_scan(vehicle, sensor)
    if scan is not None:
        _scan_rule(put, vehicle, d_w, c, scan)
    spread = min(c["merge_noise_stds"] * sensor.noise_std, c["merge_noise_hulls"] * h)
    # a noisy range: merge one surface's scatter (not under the scan rule, whose weight
    # counts the coordinates merge_distance apart on a hull's width; untrained there)
    if scan is None and spread > vals["merge_distance"]:
        put("merge_distance", spread,
            f"min({c['merge_noise_stds']:g} x the range noise's standard deviation "
            f"{sensor.noise_std:g} m, {c['merge_noise_hulls']:g} x h) = {spread:.2f} m, "
            "more than the "
            f"{vals['merge_distance']:.2f} m of the noise-free rule: the returns of one "
            "surface, scattered that much along the rays, merge into one coordinate, "
            "which averages them, instead of standing for phantom surfaces nearer and "
            "farther")
    values = {k: _clean(vals[k]) for k in _ORDER if k in vals}
    reasons = {k: why[k] for k in values}
    try:
        config = ControllerConfig().with_overrides(**values)
    except ConfigError as exc:  # pragma: no cover - every designed value is in range
        raise ConfigError(f"design: internal inconsistency: {exc}") from exc
    warnings = list(feas.warnings)
    if not reachable and not spot and feas.looks_ahead and not wide:
        warnings.append("the reachable descent is not designed: the sensor does not see "
                        "where the avoiding turn goes")
    return Design(config=config, values=MappingProxyType(values),
                  reasons=MappingProxyType(reasons), feasibility=feas,
                  warnings=tuple(warnings), vehicle=vehicle, sensor=sensor)


def _dense_scan(vehicle: VehicleProfile, sensor: SensorProfile) -> str | None:
    """Why the scan rule applies (a reason's opening), or None when it does not: a 2D
    vehicle that stops and turns on the spot, with a planar scan (a lidar) whose rays are
    closer together than the hull's diameter even at the sensor's full range
    (``S x step <= 2h``: every obstacle the hull could not pass between returns a ray,
    as far as the sensor sees, and a near one returns many)."""
    step = sensor.angular_step
    if (not (vehicle.can_stop and vehicle.can_turn_on_spot) or vehicle.dimension != 2
            or step is None):
        return None
    spacing = sensor.range * step
    if spacing > 2.0 * vehicle.hull_radius:
        return None
    return (f"stops and turns on the spot, with a dense planar scan ({sensor.rays} rays "
            f"over {sensor.fov_deg:g} deg: {spacing:.2f} m apart at the {sensor.range:g} m "
            f"range, under the hull's diameter {2 * vehicle.hull_radius:.2f} m)")


def _scan_rule(put: Any, vehicle: VehicleProfile, d_w: float, c: Mapping[str, float],
               scan: str) -> None:
    """The lengths and features of a vehicle that stops and turns on the spot with a
    dense planar scan (:func:`_dense_scan`), replacing those of the general spot rule.

    The paper's fractions of the sensor range suit a sensor that sees a few points per
    obstacle over a range comparable to the gaps; a dense scan returns every obstacle's
    outline, many points each, out to a range that may be many times the space the
    vehicle moves in. The lengths then follow the vehicle: its turn-away distance
    ``D_w = L + h`` (m) and hull radius ``h`` (m); the weight follows the points one
    obstacle returns (``2h / merge_distance`` on a hull's width). Units: m, s.
    """
    h, v, lag = vehicle.hull_radius, vehicle.speed, vehicle.heading_lag
    influence = c["scan_influence_walls"] * d_w
    merge = c["scan_merge_hulls"] * h
    reach = influence - h  # the clearance law's s_0
    s_b = min(c["scan_balance_hulls"] * h, 0.5 * reach)
    points = 2.0 * h / merge
    weight = s_b * s_b / (points * (1.0 / s_b - 1.0 / reach))  # W, m^2
    put("repulsion_law", "clearance",
        f"{scan}: the push grows as the hull's clearance closes (it sees the surface, not "
        "a centre) and vanishes at the influence distance, however many points lie beyond")
    put("body_radius", h, f"the hull radius, {h:g} m (the clearance law's hull)")
    put("reaction_distance", d_w,
        f"dense scan: the turn-away distance D_w = L + h = {d_w:.2f} m, not a fraction of "
        "the range (the weight's unit only; w_o sets the push)")
    put("influence_distance", influence,
        f"dense scan: {c['scan_influence_walls']:g} x D_w = {influence:.2f} m (the paper's "
        "factor on the distance the vehicle needs to stop and turn, not on the range)")
    put("merge_distance", merge,
        f"dense scan: {c['scan_merge_hulls']:g} x h = {merge:.2f} m: a stored coordinate is "
        "that close to the surface it stands for, so a passage keeps its width")
    put("w_o", weight / (d_w * d_w),
        f"dense scan: a hull-wide obstacle ({points:.1f} coordinates merge_distance apart) "
        f"balances the goal's pull at a hull clearance of {s_b:.2f} m "
        f"({c['scan_balance_hulls']:g} x h): W = s_b^2 / (n (1/s_b - 1/s_0)) = "
        f"{weight:.3g} m^2, over reaction_distance^2")
    cap = min(max(math.ceil(math.pi * (influence / merge) ** 2), 64), 4096)
    put("capacity", cap,
        f"dense scan: a disc of the influence distance holds at most pi (influence / merge)^2"
        f" = {cap} coordinates merge_distance apart: all that can push is kept")
    put("memory_relevance", "distance",
        "dense scan: a full memory drops the farthest first (only what lies within the "
        "influence pushes)")
    put("approach_gain", 0.0, "stops and turns at once: the rise would only steepen a "
                              "gap's walls into a barrier (preset point-robot)")
    put("path_halfwidth", influence,
        f"dense scan: the influence distance {influence:.2f} m (nothing farther pushes)")
    put("near_goal_distance", influence,
        f"dense scan: the influence distance {influence:.2f} m: the goal's pull is "
        "unscaled where obstacles push")
    forget = c["scan_forget_influences"] * influence
    put("forget_distance", forget,
        f"dense scan: {c['scan_forget_influences']:g} x influence = {forget:.2f} m behind")
    put("pin_radius", influence,
        f"dense scan: the influence distance {influence:.2f} m: what pushes is kept during "
        "an escape")
    window = c["scan_window_turns"] * 2.0 * math.pi * influence / v + lag
    put("deadlock_window", window,
        f"dense scan: {c['scan_window_turns']:g} x once round an obstacle at the influence "
        f"(2 pi x {influence:.2f} m at {v:g} m/s) plus the lag {lag:.2f} s = {window:.2f} s")
    put("escape_distance", influence,
        f"dense scan: the influence distance {influence:.2f} m (out of the obstacles' "
        "reach), doubling")
    growth = c["escape_growth_spot"]
    n = c["escape_repeats"]
    duration = influence * growth ** (n - 1.0) / v + lag
    put("escape_duration", duration,
        f"the {n:g}th escape in a row ({influence:.2f} x {growth:g}^{n - 1:g} m) at v, plus "
        "the lag")
    put("descent", "lookahead",
        f"{scan}: the scan shows which directions are free; a vehicle that turns on the "
        "spot can take the one whose step ends lowest at once")
    put("lookahead", d_w,
        f"dense scan: a step of D_w = {d_w:.2f} m, the distance run before a turn bites "
        "and the hull clears")


def _constants(given: Mapping[str, float] | None) -> dict[str, float]:
    """:data:`FREE_CONSTANTS` with ``given`` on top, checked."""
    merged = dict(FREE_CONSTANTS)
    if not given:
        return merged
    unknown = [k for k in given if k not in FREE_CONSTANTS]
    if unknown:
        raise ConfigError(unknown_names([str(k) for k in unknown], list(FREE_CONSTANTS),
                                        "design constant"))
    for name, value in given.items():
        if (isinstance(value, bool) or not isinstance(value, int | float)
                or not math.isfinite(value) or value <= 0):
            raise ConfigError(f"design constant {name!r}: expected a finite number > 0, "
                              f"got {value!r}")
        merged[name] = float(value)
    return merged


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not isinstance(value, bool):
        return float(value)
    return value


def _round(value: Any) -> Any:
    if isinstance(value, float) and value != 0.0:
        return float(f"{value:.4g}")
    return value


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        text = repr(value)
        return text if ("." in text or "e" in text) else text + ".0"
    return str(value)
