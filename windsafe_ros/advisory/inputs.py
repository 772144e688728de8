"""RiskAssessment -> the arrays the policy chooses from, with the checks that send the advice to `unknown`.

Duck-typed on the message fields (windsafe_msgs/RiskAssessment, VehicleRisk), so this module imports neither rclpy
nor the message package and its tests can use plain objects as well as real messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from operator import attrgetter
from typing import Any

import numpy as np

from windsafe_ros.contract import invalid_quality_problem, observation_problem
from windsafe_ros.physics.modes import MODE_TABLE, MODES

#: the risk node's built-in accident modes and their codes (ModeRisk.name / code), from the one table of modes; an
#: assessment's own list of modes (`Candidates.modes`) is read from its messages by name and may hold more
MODE_CODES = tuple(m.code for m in MODE_TABLE)

_ASSESSMENT_FLOATS = (
    "wind_speed_mps", "wind_speed_sd_mps", "gust_speed_mps", "wind_from_deg", "wind_from_sd_deg", "friction",
    "friction_sd", "camber", "camber_sd", "critical_wind_speed_cap_mps",
)
_RISK_FLOATS = (
    "travel_bearing_deg", "vehicle_speed_kmh", "relative_wind_angle_deg", "yaw_angle_deg", "effective_air_speed_mps",
    "system_beta", "system_probability",
)
_MODE_FLOATS = ("critical_wind_speed_mps", "beta", "probability")
_MODE_ROW = attrgetter(*_MODE_FLOATS)
_COL_BEARING, _COL_SPEED = 0, 1  # column indices in a row of _RISK_FLOATS


class InvalidInput(ValueError):
    """A RiskAssessment the advisory must not decide from (malformed, NaN, invalid wind); the text says why."""


@dataclass(frozen=True)
class Candidates:
    """The risk node's results over the ladder, as arrays: class x direction x speed x mode."""

    stamp_s: float
    classes: tuple[str, ...]  # (n_class,)
    directions: tuple[str, ...]  # (n_dir,)
    speeds_kmh: np.ndarray  # (n_speed,) ascending
    bearings_deg: np.ndarray  # (n_class, n_dir) travel bearing
    beta: np.ndarray  # (n_class, n_dir, n_speed, n_mode) accident index per mode (Snæbjörnsson et al. 2007, eq. 9)
    critical_mps: np.ndarray  # (n_class, n_dir, n_speed, n_mode) critical wind speed per mode, +inf if not reached
    gust_mps: float  # height-corrected gust the vehicles feel
    inputs: dict[str, Any]  # the assessment's scalar inputs, for the change log
    modes: tuple[str, ...] = MODES  # (n_mode,) the names of the last axis
    mode_codes: tuple[int, ...] = MODE_CODES  # (n_mode,) their ModeRisk codes
    line_speed_kmh: np.ndarray | None = None  # (n_class,) speed each class drives at (VehicleRisk of `risks`)

    @property
    def shape(self) -> tuple[int, int, int]:
        return len(self.classes), len(self.directions), len(self.speeds_kmh)


def fields_getter(example: Any, *names: str) -> attrgetter:
    """attrgetter of these fields for objects of `example`'s type: a generated ROS message's slots (`_beta`), read
    without a call of its Python property, where the type has them; the attributes otherwise (plain objects)."""
    slots = set(getattr(type(example), "__slots__", ()))
    return attrgetter(*(f"_{n}" if f"_{n}" in slots else n for n in names))


def _mode_values(risk: Any, names: tuple[str, ...]) -> list[tuple[float, float, float]]:
    """(critical wind speed, beta, probability) of each named mode of one VehicleRisk, looked up by name."""
    modes = risk.modes
    if tuple(m.name for m in modes) != names:  # another order or another set: look each one up
        by_name = {m.name: m for m in modes}
        if len(by_name) != len(modes) or set(by_name) != set(names):
            raise InvalidInput(f"{risk.vehicle_class} {risk.direction}: modes {sorted(by_name)} are not {list(names)}")
        modes = [by_name[n] for n in names]
    return [_MODE_ROW(m) for m in modes]


def _flat(msg: Any, field: str, size: int) -> np.ndarray:
    """One of the assessment's flat candidate arrays (float64[]: array.array, read without a copy per number),
    InvalidInput unless it holds `size` numbers."""
    values = np.asarray(getattr(msg, field), dtype=float)
    if values.shape != (size,):
        raise InvalidInput(f"{field} holds {values.size} numbers, not {size} (the candidate grid)")
    return values


def candidates_from_assessment(msg: Any, stamp_s: float) -> Candidates:
    """Arrays of a RiskAssessment's candidates; InvalidInput when the wind is invalid, a value is NaN or the
    candidate arrays do not fit the grid `risks` x candidate_speeds_kmh x candidate_modes (RiskAssessment.msg)."""
    quality = int(msg.wind_quality)
    bits = invalid_quality_problem(quality)
    if bits:
        raise InvalidInput(bits)
    scalars = {name: float(getattr(msg, name)) for name in _ASSESSMENT_FLOATS}
    bad = [name for name, v in scalars.items() if math.isnan(v)]
    if bad:
        raise InvalidInput(f"NaN in {', '.join(bad)}")
    gust = scalars["gust_speed_mps"]
    if not (math.isfinite(gust) and gust >= 0.0):
        raise InvalidInput(f"gust_speed_mps {gust} is not a finite non-negative speed")
    speeds = np.asarray(msg.candidate_speeds_kmh, dtype=float)
    if speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds < 0) or np.any(np.diff(speeds) <= 0):
        raise InvalidInput(f"candidate_speeds_kmh {speeds.tolist()} is not a non-empty ascending list of speeds")
    risks = msg.risks
    first = risks[0] if risks else None
    names = list(map(fields_getter(first, "vehicle_class", "direction"), risks))
    classes = tuple(dict.fromkeys(n[0] for n in names))
    directions = tuple(dict.fromkeys(n[1] for n in names))
    n_class, n_dir, n_speed = len(classes), len(directions), speeds.size
    if not risks or names != [(c, d) for c in classes for d in directions]:
        raise InvalidInput(f"{len(risks)} risks are not {n_class} classes x {n_dir} directions in order")
    mode_names = tuple(map(str, msg.candidate_modes))
    codes = tuple(map(int, msg.candidate_mode_codes))
    if not mode_names or len(set(mode_names)) != len(mode_names) or len(codes) != len(mode_names):
        raise InvalidInput(f"candidate_modes {list(mode_names)} with codes {list(codes)} are not a list of "
                           "distinct modes, one code each")
    n_mode = len(mode_names)
    grid = (n_class, n_dir, n_speed, n_mode)
    size = n_class * n_dir * n_speed
    per_mode = [_flat(msg, f, size * n_mode).reshape(grid) for f in (
        "candidate_critical_wind_speed_mps", "candidate_beta", "candidate_probability")]
    per_speed = [_flat(msg, f, size) for f in (
        "candidate_yaw_angle_deg", "candidate_effective_air_speed_mps", "candidate_system_beta",
        "candidate_system_probability")]
    if any(np.isnan(a).any() for a in (*per_mode, *per_speed)):
        raise InvalidInput("NaN in candidates")
    risk_rows = np.array(list(map(fields_getter(first, *_RISK_FLOATS), risks)), dtype=float)
    risk_modes = np.array([_mode_values(r, mode_names) for r in risks], dtype=float).reshape(len(risks), -1)
    bad_risk = np.isnan(risk_rows).any(axis=1) | np.isnan(risk_modes).any(axis=1)
    if bad_risk.any():
        r = risks[int(np.argmax(bad_risk))]
        raise InvalidInput(f"NaN in risks ({r.vehicle_class} {r.direction})")
    scalars["wind_quality"] = quality
    scalars["surface_state"] = str(msg.surface_state)
    scalars["exposure"] = str(msg.exposure)
    return Candidates(
        stamp_s=float(stamp_s), classes=classes, directions=directions, speeds_kmh=speeds,
        bearings_deg=risk_rows[:, _COL_BEARING].reshape(n_class, n_dir), beta=per_mode[1], critical_mps=per_mode[0],
        gust_mps=gust, inputs=scalars, modes=mode_names, mode_codes=codes,
        line_speed_kmh=risk_rows[:, _COL_SPEED].reshape(n_class, n_dir)[:, 0],
    )


def wind_problem(msg: Any) -> str | None:
    """Why a WindObservation makes the advice unknown (invalid quality bits, or numbers that cannot be used:
    `contract.observation_problem`, the risk node's check), or None."""
    bits = invalid_quality_problem(int(msg.quality))
    if bits:
        return bits
    problem = observation_problem(msg)
    return None if problem is None else f"wind {problem}"
