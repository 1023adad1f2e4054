"""Range sensors: what a vehicle at a given state can see of a :class:`World`.

A sensor casts a fixed fan of rays from the vehicle position and reports the world-frame
points where they hit, with the index of the beam that saw each (:class:`Detections`).
World frame: x, y horizontal, z up, metres. Body frame: x forward, y left, z up.

Error model, common to all sensors (all randomness from the ``rng`` passed to ``sense``):

- ``noise_std``: Gaussian noise on the measured range of a true hit, clipped to
  ``[0, max_range]``; the reported point is where the *measured* range puts it.
- ``dropout``: probability that a true hit is lost.
- ``false_rate``: probability per ray and scan of a spurious return (a fish, bubbles),
  at a uniformly random range over the ray's unobstructed part
  ``[0, min(true range, max_range)]``. A ray reports one echo: the spurious return
  masks the true hit behind it.
- ``dead_beams``: indices of beams (a beams sensor) or rays (omni, lidar) that never
  return: neither a true hit nor a spurious echo (a failed transducer, a cut cable).
  Deterministic; the random numbers are drawn for every ray as without it, so the other
  rays see the same noise, dropouts and echoes as on the fault-free sensor.

:meth:`_Sensor.with_errors` gives a copy of a sensor with other error parameters (the
simulator applies a scenario's ``dead_beams`` and a fault variant's errors with it).

Random numbers are drawn in a fixed order per scan (dropout, noise, spurious returns;
one vector of ``rays`` values each, only for the non-zero parameters), so results are
deterministic per seed.
"""

from __future__ import annotations

import contextlib
import copy
import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from apfnav.control.limits import MAX_LENGTH, MAX_SENSOR_RANGE, MIN_LENGTH
from apfnav.errors import ConfigError, InputError
from apfnav.sim import jit_raycast
from apfnav.sim.checks import finite_number
from apfnav.sim.state import VehicleState
from apfnav.sim.world import Circle, Point, World

__all__ = [
    "Detections",
    "Beam",
    "PAPER_BEAMS",
    "OmniSensor",
    "BeamSensor",
    "LidarSensor",
    "body_to_world",
]

# Limits of a sensor (range and noise: apfnav.control.limits); the scenario files' limits
# (apfnav.scenarios.bounds) are these.
MAX_RAYS = 10_000
"""Rays of an omni / lidar sensor, or of one beam."""
MAX_BEAMS = 1_000
"""Beams of a beams sensor."""
MAX_TOTAL_RAYS = 100_000
"""Rays of a sensor, all beams together."""


def body_to_world(attitude: Any) -> np.ndarray:
    """Rotation matrix (3, 3) taking body-frame vectors to the world frame.

    ``attitude`` = (roll, pitch, yaw), rad, ZYX order: R = Rz(yaw) Ry(pitch) Rx(roll), with
    pitch positive nose up (body +x at pitch p, yaw 0 points at world (cos p, 0, sin p))
    and roll positive right side down (body +y, the left side, goes up).
    """
    a = np.asarray(attitude, dtype=float)
    if a.shape != (3,):
        raise InputError(f"attitude: expected shape (3,) roll, pitch, yaw, got {a.shape}")
    return _rotation(*a.tolist())


def _rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """:func:`body_to_world` of three floats (rad), unchecked (a scan's hot path)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    # Rz(yaw) @ Ry(pitch) @ Rx(roll) multiplied out, with the nose-up pitch matrix
    # Ry = [[cp, 0, -sp], [0, 1, 0], [sp, 0, cp]]. One flat list, then the (3, 3) shape
    # (the same C-ordered array as from nested rows, made faster).
    return np.array(
        [
            cy * cp, -cy * sp * sr - sy * cr, -cy * sp * cr + sy * sr,
            sy * cp, -sy * sp * sr + cy * cr, -sy * sp * cr - cy * sr,
            sp, cp * sr, cp * cr,
        ]
    ).reshape(3, 3)


# --------------------------------------------------------------------------- detections


@dataclass(frozen=True, eq=False)
class Detections:
    """One scan's returns.

    Attributes:
        points: (N, D) world-frame hit points, m (at the measured range).
        beams: (N,) int64, index of the beam (or ray) that saw each point.
        ranges: (N,) measured range from the vehicle, m.
    """

    points: np.ndarray
    beams: np.ndarray
    ranges: np.ndarray

    def __post_init__(self) -> None:
        pts = np.array(self.points, dtype=float)
        beams = np.array(self.beams, dtype=np.int64)
        ranges = np.array(self.ranges, dtype=float)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3):
            raise ConfigError(f"Detections.points: expected shape (N, 2|3), got {pts.shape}")
        n = pts.shape[0]
        if beams.shape != (n,):
            raise ConfigError(f"Detections.beams: expected shape ({n},), got {beams.shape}")
        if ranges.shape != (n,):
            raise ConfigError(f"Detections.ranges: expected shape ({n},), got {ranges.shape}")
        for name, arr in (("points", pts), ("beams", beams), ("ranges", ranges)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def _owned(cls, points: np.ndarray, beams: np.ndarray, ranges: np.ndarray) -> Detections:
        """Detections of fresh arrays the caller gives away (float (N, D), int64 (N,),
        float (N,)): made read-only in place, not copied or checked again (a sensor's
        scan, the hot path)."""
        out = object.__new__(cls)
        for name, arr in (("points", points), ("beams", beams), ("ranges", ranges)):
            arr.setflags(write=False)
            object.__setattr__(out, name, arr)
        return out

    @classmethod
    def empty(cls, dimension: int) -> Detections:
        """No detections, points of shape (0, dimension)."""
        if dimension not in (2, 3):
            raise ConfigError(f"Detections.empty: dimension must be 2 or 3, got {dimension!r}")
        return cls(np.zeros((0, dimension)), np.zeros(0, dtype=np.int64), np.zeros(0))

    @property
    def dimension(self) -> int:
        """2 or 3."""
        return int(self.points.shape[1])

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Detections):
            return NotImplemented
        return (
            np.array_equal(self.points, other.points)
            and np.array_equal(self.beams, other.beams)
            and np.array_equal(self.ranges, other.ranges)
        )

    __hash__ = None  # type: ignore[assignment]


# --------------------------------------------------------------------------- beams


@dataclass(frozen=True)
class Beam:
    """A sensor beam in the body frame (x forward, y left, z up), angles in rad.

    ``azimuth`` positive to the left (towards body +y), ``elevation`` positive up. With
    ``cone_width`` > 0 (full apex angle, < pi) the beam is sampled by ``rays`` rays: the
    centre ray plus rings at evenly spaced angles up to ``cone_width / 2``, ring m holding
    6 m rays (the last ring takes what is left), so 1, 7, 19, 37 ... fill whole rings.
    With ``cone_width`` 0 and ``rays`` > 1 the rays coincide (repeated pings, each with
    its own noise and dropout).
    """

    azimuth: float
    elevation: float
    cone_width: float = 0.0
    rays: int = 1

    def __post_init__(self) -> None:
        for name in ("azimuth", "elevation", "cone_width"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float | np.number):
                raise ConfigError(f"Beam.{name}: expected a finite number (rad), got {v!r}")
            try:
                x = float(v)
            except OverflowError:  # an int beyond the float range
                x = math.inf
            if not math.isfinite(x):
                raise ConfigError(f"Beam.{name}: expected a finite number (rad), got {v!r}")
            if abs(x) > 2.0 * math.pi:
                raise ConfigError(f"Beam.{name}: expected a value in [-2 pi, 2 pi] rad, "
                                  f"got {v!r}")
            object.__setattr__(self, name, x)
        if not abs(self.elevation) <= math.pi / 2:
            raise ConfigError(
                f"Beam.elevation: expected a value in [-pi/2, pi/2], got {self.elevation}"
            )
        if not 0.0 <= self.cone_width < math.pi:
            raise ConfigError(
                f"Beam.cone_width: expected 0 <= cone_width < pi, got {self.cone_width}"
            )
        rays = self.rays
        if isinstance(rays, bool) or not isinstance(rays, int | np.integer) or rays < 1:
            raise ConfigError(f"Beam.rays: expected an integer >= 1, got {rays!r}")
        if rays > MAX_RAYS:
            raise ConfigError(f"Beam.rays: expected an integer in [1, {MAX_RAYS}], got {rays!r}")
        object.__setattr__(self, "rays", int(rays))

    @property
    def axis(self) -> np.ndarray:
        """Unit body-frame direction (3,) of the beam's centre."""
        ce, se = math.cos(self.elevation), math.sin(self.elevation)
        return np.array([ce * math.cos(self.azimuth), ce * math.sin(self.azimuth), se])

    def directions(self) -> np.ndarray:
        """Body-frame unit directions (rays, 3) of the rays sampling the beam."""
        a = self.axis
        if self.rays == 1 or self.cone_width == 0.0:
            return np.repeat(a[None, :], self.rays, axis=0)
        # Two unit vectors perpendicular to the axis: "left" (horizontal) and "up".
        u = np.array([-math.sin(self.azimuth), math.cos(self.azimuth), 0.0])
        v = np.cross(a, u)
        remaining = self.rays - 1
        rings = 0
        while 3 * rings * (rings + 1) < remaining:
            rings += 1
        theta, phi = [0.0], [0.0]
        for m in range(1, rings + 1):
            count = min(6 * m, remaining)
            remaining -= count
            theta += [0.5 * self.cone_width * m / rings] * count
            phi += list(2 * math.pi * np.arange(count) / count)
        th, ph = np.array(theta)[:, None], np.array(phi)[:, None]
        return np.cos(th) * a + np.sin(th) * (np.cos(ph) * u + np.sin(ph) * v)


PAPER_BEAMS: tuple[Beam, ...] = (
    Beam(0.0, 0.0),
    Beam(math.radians(30.0), math.radians(-30.0)),
    Beam(math.radians(-30.0), math.radians(-30.0)),
)
"""The paper's three beams: forward, left-down and right-down (30 deg, 30 deg down)."""


# --------------------------------------------------------------------------- sensors


class _Sensor:
    """Common parameters, validation and the error model. Instances are immutable."""

    dimension: int | None

    def __init__(self, range: float, noise_std: float, dropout: float, false_rate: float):
        object.__setattr__(self, "dead_beams", ())
        name = type(self).__name__
        checked = {
            "max_range": finite_number(range, "range", owner=name, low=MIN_LENGTH,
                                       high=MAX_SENSOR_RANGE),
            "noise_std": finite_number(noise_std, "noise_std", owner=name, low=0.0,
                                       high=MAX_LENGTH),
            "dropout": finite_number(dropout, "dropout", owner=name, low=0.0, high=1.0),
            "false_rate": finite_number(false_rate, "false_rate", owner=name, low=0.0,
                                        high=1.0),
        }
        for key, value in checked.items():
            object.__setattr__(self, key, value)
        jit_raycast.warm_up()  # compile the ray casts now, not inside the first scan

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __repr__(self) -> str:
        dead = f", dead_beams={self.dead_beams}" if self.dead_beams else ""
        return (
            f"{type(self).__name__}({self._describe()}range={self.max_range}, "
            f"noise_std={self.noise_std}, dropout={self.dropout}, false_rate={self.false_rate}"
            f"{dead})"
        )

    @property
    def beam_count(self) -> int | None:
        """How many beam indices the sensor reports (beams of a beams sensor, rays of an
        omni or lidar sensor); None when unknown."""
        beams = getattr(self, "_beams", None)
        if beams is None:
            return None
        return int(np.max(beams)) + 1 if len(beams) else 0

    def _set_dead_beams(self, dead_beams: Any) -> None:
        """Check and store ``dead_beams`` (distinct integers in [0, beam_count))."""
        name = type(self).__name__
        try:
            items = tuple(dead_beams)
        except TypeError:
            raise ConfigError(f"{name}.dead_beams: expected a sequence of beam indices, got "
                              f"{dead_beams!r}") from None
        count = self.beam_count
        for i, b in enumerate(items):
            if isinstance(b, bool) or not isinstance(b, int | np.integer) or b < 0:
                raise ConfigError(f"{name}.dead_beams[{i}]: expected an integer >= 0, "
                                  f"got {b!r}")
            if count is not None and b >= count:
                raise ConfigError(f"{name}.dead_beams[{i}]: the sensor has {count} beam "
                                  f"indices (0 to {count - 1}), got {b!r}")
        if len(set(items)) != len(items):
            raise ConfigError(f"{name}.dead_beams: expected distinct indices, got "
                              f"{list(items)}")
        object.__setattr__(self, "dead_beams", tuple(sorted(int(b) for b in items)))

    def with_errors(self, **changes: Any) -> _Sensor:
        """A copy of this sensor with other error parameters: any of ``noise_std`` (m),
        ``dropout``, ``false_rate`` (in [0, 1]) and ``dead_beams`` (indices), checked as
        by the constructor; the geometry (range, rays, beams) is the same."""
        known = ("noise_std", "dropout", "false_rate", "dead_beams")
        unknown = [k for k in changes if k not in known]
        if unknown:
            raise ConfigError(f"{type(self).__name__}.with_errors: unknown parameter(s) "
                              f"{', '.join(unknown)} (valid: {', '.join(known)})")
        out = copy.copy(self)
        probe = type(self).__new__(type(self))  # checks the values, named as this class
        _Sensor.__init__(probe, self.max_range,
                         changes.get("noise_std", self.noise_std),
                         changes.get("dropout", self.dropout),
                         changes.get("false_rate", self.false_rate))
        for key in ("noise_std", "dropout", "false_rate"):
            object.__setattr__(out, key, getattr(probe, key))
        if "dead_beams" in changes:
            out._set_dead_beams(changes["dead_beams"])
        return out

    def _describe(self) -> str:  # pragma: no cover - overridden
        return ""

    @property
    def ideal(self) -> bool:
        """True when the sensor has no noise, dropouts or spurious returns."""
        return self.noise_std == 0.0 and self.dropout == 0.0 and self.false_rate == 0.0

    def ray_directions(self, state: VehicleState) -> tuple[np.ndarray, np.ndarray]:
        """World-frame unit ray directions (R, D) and the beam index (R,) of each."""
        raise NotImplementedError  # pragma: no cover

    def _raycast(
        self, world: World, pos: np.ndarray, dirs: np.ndarray, state: VehicleState
    ) -> np.ndarray:
        """True range (R,) of each ray, inf where no hit within range."""
        return world.raycast(pos, dirs, self.max_range)[0]

    def sense(
        self, world: World, state: VehicleState, rng: np.random.Generator | None = None
    ) -> Detections:
        """Cast the rays from ``state.position`` into ``world`` and apply the error model.

        ``rng`` is required unless the sensor is ideal.
        """
        D = world.dimension
        if self.dimension is not None and self.dimension != D:
            raise InputError(
                f"world: {type(self).__name__} works in {self.dimension}D, the world is {D}D"
            )
        pos = np.asarray(state.position, dtype=float)
        if pos.shape != (D,):
            raise InputError(
                f"state.position: expected shape ({D},) for a {D}D world, got {pos.shape}"
            )
        if rng is None and not self.ideal:
            raise InputError("rng: a sensor with noise, dropout or false returns needs a Generator")
        dirs, beams = self.ray_directions(state)
        true = self._raycast(world, pos, dirs, state)
        return self._detections(D, pos, true, dirs, beams, rng)

    def _detections(self, D: int, pos: np.ndarray, true: np.ndarray, dirs: np.ndarray,
                    beams: np.ndarray, rng: np.random.Generator | None) -> Detections:
        """The error model applied to the true ranges ``true`` (R,) of the rays ``dirs``
        (R, D) cast from ``pos`` (D,), m: the scan's :class:`Detections` (``true`` is
        not kept: a caller may reuse its buffer)."""
        R = true.shape[0]
        hit = np.isfinite(true)
        measured = true
        if self.dropout > 0.0:
            hit &= rng.random(R) >= self.dropout
        if self.noise_std > 0.0:
            noise = rng.standard_normal(R) * self.noise_std
            measured = np.clip(true + noise, 0.0, self.max_range)
        if self.false_rate > 0.0:
            spurious = rng.random(R) < self.false_rate
            visible = np.minimum(true, self.max_range)
            fake = rng.random(R) * visible
            measured = np.where(spurious, fake, measured)
            hit |= spurious
        if self.dead_beams:  # after every draw: the other rays' randomness is unchanged
            hit &= ~np.isin(beams, self.dead_beams)
        keep = hit.nonzero()[0]  # np.flatnonzero of a 1-D array, without its call
        if keep.shape[0] == 0:  # open water: the (immutable) empty scan
            empty = _EMPTY.get(D)
            if empty is None:
                empty = _EMPTY[D] = Detections.empty(D)
            return empty
        r = measured[keep]  # fancy indexing: fresh arrays, owned by the Detections
        return Detections._owned(pos + r[:, None] * dirs[keep],
                                 np.asarray(beams[keep], dtype=np.int64), r)

    def scanner(self, world: World) -> Callable[[VehicleState, np.random.Generator | None],
                                                  Detections]:
        """``scan(state, rng)``: :meth:`sense` of ``world`` for one run (the simulator's
        loop), the same detections bit for bit, with what does not change between scans
        prepared once: the world's packed tables, writable ray directions (an omni
        sensor's) and the output buffers of the compiled cast, which is called directly
        with the frame transform (a beams sensor's) done from the attitude's floats.

        Applies to an omni or beams sensor (not a subclass with its own ray directions or
        cast) in a :class:`World` the compiled kernels know, with the compiled ray casts
        enabled when the scanner is made (:func:`apfnav.sim.jit_raycast.enabled` is read
        once, here); otherwise ``scan`` is :meth:`sense` itself. A state the fast path
        does not expect (a position not a float64 (D,) array, an attitude not a (3,)
        array) goes through :meth:`sense`, which names the problem.
        """
        def sense(state: VehicleState, rng: np.random.Generator | None = None) -> Detections:
            return self.sense(world, state, rng)

        D = world.dimension
        cls = type(self)
        kind = ("omni" if cls.ray_directions is OmniSensor.ray_directions else
                "beams" if cls.ray_directions is BeamSensor.ray_directions else None)
        if (kind is None or cls._raycast is not _Sensor._raycast or type(world) is not World
                or (self.dimension is not None and self.dimension != D)
                or not len(world) or not jit_raycast.enabled()):
            return sense
        packed = world._jit_packed()
        if packed is None:
            return sense
        cast = jit_raycast.kernels()["cast"]
        fl, it = packed
        beams = self._beams
        R = int(beams.shape[0])
        dist = np.empty(R)
        hit = np.empty(R, dtype=np.int64)
        origin = np.empty((1, D))
        no_t = np.empty((0, 0))
        max_range = float(self.max_range)
        needs_rng = not self.ideal
        body = self._body if kind == "beams" else None
        omni = np.array(self._dirs[D]) if kind == "omni" else None  # writable, C order

        def scan(state: VehicleState, rng: np.random.Generator | None = None) -> Detections:
            pos = state.position
            if (type(pos) is not np.ndarray or pos.shape != (D,) or pos.dtype != np.float64
                    or (rng is None and needs_rng)):
                return self.sense(world, state, rng)
            if body is not None:  # BeamSensor.ray_directions, from the attitude's floats
                att = state.attitude
                if type(att) is not np.ndarray or att.shape != (3,):
                    return self.sense(world, state, rng)
                dirs = body @ _rotation(*att.tolist()).T
            else:  # an omni sensor's fixed rays
                dirs = omni
            origin[0] = pos
            if not cast(fl, it, origin, dirs, True, max_range, dist, hit, no_t, False):
                return self.sense(world, state, rng)  # a bad direction: the checked path
            return self._detections(D, pos, dist, dirs, beams, rng)

        return scan


_EMPTY: dict[int, Detections] = {}


def _count(owner: str, name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ConfigError(f"{owner}.{name}: expected an integer >= 1, got {value!r}")
    if value > MAX_RAYS:
        raise ConfigError(f"{owner}.{name}: expected an integer in [1, {MAX_RAYS}], "
                          f"got {value!r}")
    return int(value)


def _fibonacci_sphere(n: int) -> np.ndarray:
    """n near-uniform unit vectors (n, 3) on the sphere (deterministic)."""
    i = np.arange(n)
    z = 1.0 - (2.0 * i + 1.0) / n
    r = np.sqrt(1.0 - z * z)
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


class OmniSensor(_Sensor):
    """All-round range sensor, independent of attitude, 2D or 3D (``dimension`` None).

    2D: ``rays`` rays at angles 2 pi k / rays from +x (symmetric about the x-axis when
    ``rays`` is even). 3D: a Fibonacci sphere of ``rays`` directions. Beam index = ray k.
    """

    dimension = None

    def __init__(
        self,
        range: float = 30.0,
        rays: int = 64,
        noise_std: float = 0.0,
        dropout: float = 0.0,
        false_rate: float = 0.0,
        dead_beams: Any = (),
    ):
        super().__init__(range, noise_std, dropout, false_rate)
        n = _count("OmniSensor", "rays", rays)
        a = 2.0 * math.pi * np.arange(n) / n
        d2 = np.column_stack([np.cos(a), np.sin(a)])
        for arr in (d2, beams := np.arange(n, dtype=np.int64), d3 := _fibonacci_sphere(n)):
            arr.setflags(write=False)
        object.__setattr__(self, "rays", n)
        object.__setattr__(self, "_dirs", {2: d2, 3: d3})
        object.__setattr__(self, "_beams", beams)
        self._set_dead_beams(dead_beams)

    def _describe(self) -> str:
        return f"rays={self.rays}, "

    def ray_directions(self, state: VehicleState) -> tuple[np.ndarray, np.ndarray]:
        """The fixed directions for the state's dimension, and beam index k."""
        return self._dirs[state.dimension], self._beams


class BeamSensor(_Sensor):
    """A few body-fixed beams (3D only), e.g. the paper's forward/left-down/right-down
    sonar; directions follow the vehicle attitude (see :func:`body_to_world`)."""

    dimension = 3

    def __init__(
        self,
        beams: tuple[Beam, ...] = PAPER_BEAMS,
        range: float = 30.0,
        noise_std: float = 0.0,
        dropout: float = 0.0,
        false_rate: float = 0.0,
        dead_beams: Any = (),
    ):
        super().__init__(range, noise_std, dropout, false_rate)
        try:
            beams = tuple(beams)
        except TypeError:
            raise ConfigError(
                f"BeamSensor.beams: expected a sequence of Beam, got {beams!r}"
            ) from None
        if not beams:
            raise ConfigError("BeamSensor.beams: expected at least one Beam")
        if len(beams) > MAX_BEAMS:
            raise ConfigError(f"BeamSensor.beams: expected at most {MAX_BEAMS} beams, got "
                              f"{len(beams)}")
        for i, b in enumerate(beams):
            if not isinstance(b, Beam):
                raise ConfigError(f"BeamSensor.beams[{i}]: expected a Beam, got {b!r}")
        total = sum(b.rays for b in beams if isinstance(b, Beam))
        if total > MAX_TOTAL_RAYS:
            raise ConfigError(f"BeamSensor.beams: expected at most {MAX_TOTAL_RAYS} rays in "
                              f"all, got {total}")
        body = np.concatenate([b.directions() for b in beams])
        index = np.repeat(np.arange(len(beams), dtype=np.int64), [b.rays for b in beams])
        body.setflags(write=False)
        index.setflags(write=False)
        object.__setattr__(self, "beams", beams)
        object.__setattr__(self, "rays", int(body.shape[0]))
        object.__setattr__(self, "_body", body)
        object.__setattr__(self, "_beams", index)
        self._set_dead_beams(dead_beams)

    def _describe(self) -> str:
        return f"beams={self.beams!r}, "

    def ray_directions(self, state: VehicleState) -> tuple[np.ndarray, np.ndarray]:
        """Body-frame beam rays rotated to the world by the state's attitude."""
        return self._body @ body_to_world(state.attitude).T, self._beams


class LidarSensor(_Sensor):
    """Planar scanning LiDAR (2D only): ``rays`` rays evenly spread over ``fov`` rad,
    centred on the vehicle heading (yaw). Beam index k counts counter-clockwise from
    the rightmost ray at yaw - fov / 2 (a full 2 pi fov has no duplicate end ray).

    Defaults are those of a Hokuyo UTM-30LX class scanner (the BARN robot's): 270 deg,
    720 rays (0.375 deg apart), 30 m. ``noise_std`` (m) is Gaussian range noise; dropout
    and false returns as for every sensor (module docstring).

    Discs (:class:`~apfnav.sim.world.Circle`, 2D :class:`~apfnav.sim.world.Point`) are
    cast by a sparse path: each disc subtends the angular interval
    ``bearing +- asin(r / d)`` seen from the sensor, so only the rays inside it (plus one
    either side, for rounding) are tested against it, with the same quadratic as
    :meth:`World.raycast <apfnav.sim.world.World.raycast>`. A cluttered world of a few
    hundred cylinders then costs a few thousand ray-disc tests per scan instead of
    ``rays x discs``. Other obstacles, and a sensor inside a disc, use
    :meth:`World.raycast`. With the compiled ray casts (:mod:`apfnav.sim.jit_raycast`)
    the disc path is one compiled loop giving the same ranges.
    """

    dimension = 2

    def __init__(
        self,
        fov: float = math.radians(270.0),
        rays: int = 720,
        range: float = 30.0,
        noise_std: float = 0.0,
        dropout: float = 0.0,
        false_rate: float = 0.0,
        dead_beams: Any = (),
    ):
        super().__init__(range, noise_std, dropout, false_rate)
        jit_raycast.warm_up(lidar=True)
        fov = finite_number(fov, "fov", owner="LidarSensor", low=0.0, high=2.0 * math.pi,
                            open_low=True)
        n = _count("LidarSensor", "rays", rays)
        if n == 1:
            offsets = np.zeros(1)
        elif fov >= 2.0 * math.pi - 1e-12:
            offsets = -math.pi + 2.0 * math.pi * np.arange(n) / n
        else:
            offsets = np.linspace(-fov / 2.0, fov / 2.0, n)
        offsets.setflags(write=False)
        beams = np.arange(n, dtype=np.int64)
        beams.setflags(write=False)
        object.__setattr__(self, "fov", fov)
        object.__setattr__(self, "rays", n)
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "_beams", beams)
        self._set_dead_beams(dead_beams)

    def _describe(self) -> str:
        return f"fov={self.fov}, rays={self.rays}, "

    def ray_directions(self, state: VehicleState) -> tuple[np.ndarray, np.ndarray]:
        """Directions at yaw + offsets."""
        a = state.yaw + self.offsets
        return np.column_stack([np.cos(a), np.sin(a)]), self._beams

    def _raycast(
        self, world: World, pos: np.ndarray, dirs: np.ndarray, state: VehicleState
    ) -> np.ndarray:
        """True range of each ray: the sparse disc path (class docstring), then the
        remaining obstacles through :meth:`World.raycast`."""
        n = self.rays
        if n < 2:
            return world.raycast(pos, dirs, self.max_range)[0]
        C, r, rest = _disc_table(world)
        R = self.max_range
        if jit_raycast.enabled():
            return self._raycast_jit(world, pos, dirs, state, C, r, rest)
        T = np.full(n, np.inf)
        if C.shape[0]:
            rel = C - pos
            d2 = np.einsum("md,md->m", rel, rel)
            if np.any(d2 <= r * r):  # inside a disc: the general kernel's convention
                return world.raycast(pos, dirs, R)[0]
            d = np.sqrt(d2)
            near = d - r <= R
            if not near.all():
                C, r, rel, d = C[near], r[near], rel[near], d[near]
            if C.shape[0]:
                step = float(self.offsets[1] - self.offsets[0])
                off0 = float(self.offsets[0])
                half = np.arcsin(r / d)
                u = np.arctan2(rel[:, 1], rel[:, 0]) - state.yaw
                u = (u + math.pi) % (2.0 * math.pi) - math.pi
                full = self.fov >= 2.0 * math.pi - 1e-12
                shifts = (0.0,) if full else (-2.0 * math.pi, 0.0, 2.0 * math.pi)
                ks, js = [], []
                for shift in shifts:
                    lo = np.ceil((u + shift - half - off0) / step).astype(np.int64) - 1
                    hi = np.floor((u + shift + half - off0) / step).astype(np.int64) + 1
                    if not full:
                        lo = np.maximum(lo, 0)
                        hi = np.minimum(hi, n - 1)
                    cnt = np.maximum(hi - lo + 1, 0)
                    total = int(cnt.sum())
                    if total == 0:
                        continue
                    j = np.repeat(np.arange(C.shape[0]), cnt)
                    start = np.cumsum(cnt) - cnt
                    k = lo[j] + (np.arange(total) - start[j])
                    ks.append(k % n if full else k)
                    js.append(j)
                if ks:
                    k = np.concatenate(ks)
                    j = np.concatenate(js)
                    dk = dirs[k]
                    m = pos - C[j]
                    a = np.einsum("pd,pd->p", dk, dk) + 1e-300
                    b = np.einsum("pd,pd->p", m, dk)
                    c = np.einsum("pd,pd->p", m, m) - r[j] * r[j]
                    with np.errstate(invalid="ignore"):
                        sq = np.sqrt(b * b - a * c)
                    tn = -(b + sq) / a
                    tf = (sq - b) / a
                    t = np.maximum(tn, 0.0)
                    t = np.where((tn <= tf) & (tf >= 0.0) & (t <= R), t, np.inf)
                    np.minimum.at(T, k, t)
        if rest is not None:
            T = np.minimum(T, rest.raycast(pos, dirs, R)[0])
        return T

    def _raycast_jit(self, world: World, pos: np.ndarray, dirs: np.ndarray,
                     state: VehicleState, C: np.ndarray, r: np.ndarray,
                     rest: World | None) -> np.ndarray:
        """:meth:`_raycast` by the compiled kernels (the same ranges)."""
        R = self.max_range
        T = np.empty(self.rays)
        if C.shape[0]:
            p = np.array(pos, dtype=float)
            d = dirs if dirs.flags.c_contiguous and dirs.flags.writeable else np.array(dirs)
            full = self.fov >= 2.0 * math.pi - 1e-12
            step = float(self.offsets[1] - self.offsets[0])
            if not jit_raycast.cast_discs(p, float(state.yaw), float(self.offsets[0]), step,
                                          self.rays, full, C, r, d, R, T):
                return world.raycast(pos, dirs, R)[0]  # inside a disc
        else:
            T.fill(np.inf)
        if rest is not None:
            T = np.minimum(T, rest.raycast(pos, dirs, R)[0])
        return T


_DISC_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _disc_table(world: World) -> tuple[np.ndarray, np.ndarray, World | None]:
    """(centres (M, 2), radii (M,), the world of the other obstacles or None), cached
    per world (worlds are immutable): a :class:`World` keeps its table on itself, built
    on first use without consulting the weak dictionary (hashing a world hashes every
    obstacle's bytes: about 0.3 ms for a BARN world's ~190 discs); only another
    world-like object is cached in the weak dictionary."""
    is_world = isinstance(world, World)
    if is_world:
        entry = world.__dict__.get("_disc_table")
        if entry is not None:
            return entry
    else:
        try:
            return _DISC_TABLES[world]
        except (KeyError, TypeError):
            pass
    discs, others = [], []
    for ob in world.obstacles:
        if isinstance(ob, Circle | Point) and ob.dimension == 2:
            discs.append(ob)
        else:
            others.append(ob)
    C = np.array([ob.center if isinstance(ob, Circle) else ob.position for ob in discs],
                 dtype=float).reshape(-1, 2)
    r = np.array([ob.radius for ob in discs], dtype=float)
    entry = (C, r, World(tuple(others), world.dimension) if others else None)
    if is_world:
        object.__setattr__(world, "_disc_table", entry)
        return entry
    with contextlib.suppress(TypeError):  # an unhashable world: no cache
        _DISC_TABLES[world] = entry
    return entry
