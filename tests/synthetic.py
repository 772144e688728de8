"""Hand-built advisory inputs for tests and benchmarks (a fixture, not shipped in the wheel): Candidates arrays and
real RiskAssessment messages.

No physics here: beta and critical wind speeds are given directly, so that a test knows the right answer without
running the code under test. `assessment_msg` imports windsafe_msgs (not rclpy) inside the function.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.special import ndtr

from windsafe_ros.advisory.inputs import Candidates

LADDER_KMH = (20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)


def make_candidates(beta: np.ndarray, critical_mps: np.ndarray | float = np.inf, gust_mps: float = 10.0,
                    stamp_s: float = 0.0, classes: Sequence[str] = ("high_sided_lorry_laden", "car"),
                    directions: Sequence[str] = ("northbound", "southbound"),
                    speeds_kmh: Sequence[float] = LADDER_KMH, bearings_deg: Sequence[float] | None = None,
                    ) -> Candidates:
    """Candidates with beta/critical broadcast to (n_class, n_dir, n_speed, 3)."""
    shape = (len(classes), len(directions), len(speeds_kmh), 3)
    beta = np.broadcast_to(np.asarray(beta, dtype=float), shape).copy()
    crit = np.broadcast_to(np.asarray(critical_mps, dtype=float), shape).copy()
    if bearings_deg is None:  # the site's two directions of a road at 350 deg: northbound, southbound, ...
        bearings_deg = [(350.0 + 180.0 * j) % 360.0 for j in range(len(directions))]
    bearings = np.broadcast_to(np.asarray(bearings_deg, dtype=float), shape[:2]).copy()
    return Candidates(stamp_s=float(stamp_s), classes=tuple(classes), directions=tuple(directions),
                      speeds_kmh=np.asarray(speeds_kmh, dtype=float), bearings_deg=bearings, beta=beta,
                      critical_mps=crit, gust_mps=float(gust_mps), inputs={"gust_speed_mps": float(gust_mps)})


def candidate_arrays(msg: Any) -> dict[str, np.ndarray]:
    """A RiskAssessment's flat candidate arrays by their documented layout (RiskAssessment.msg): the `candidate_`
    fields without that prefix, shaped (len(risks), n_speed, n_mode) or, per speed, (len(risks), n_speed)."""
    n_risk, n_speed, n_mode = len(msg.risks), len(msg.candidate_speeds_kmh), len(msg.candidate_modes)
    out = {}
    for field in ("critical_wind_speed_mps", "beta", "probability"):
        out[field] = np.asarray(getattr(msg, f"candidate_{field}"), dtype=float).reshape(n_risk, n_speed, n_mode)
    for field in ("yaw_angle_deg", "effective_air_speed_mps", "governing_mode", "system_beta", "system_probability"):
        out[field] = np.asarray(getattr(msg, f"candidate_{field}"), dtype=float).reshape(n_risk, n_speed)
    return out


def assessment_msg(c: Candidates, *, wind_quality: int = 0, wind_speed_mps: float | None = None,
                   wind_from_deg: float = 260.0, station_id: str = "test_station") -> Any:
    """A windsafe_msgs/RiskAssessment carrying the candidates of `c` (stamp = c.stamp_s)."""
    from windsafe_msgs.msg import ModeRisk, RiskAssessment, VehicleRisk

    msg = RiskAssessment(station_id=station_id, road_id="test_road")
    msg.header.frame_id = station_id
    sec = int(np.floor(c.stamp_s))
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, int(round((c.stamp_s - sec) * 1e9))
    msg.wind_speed_mps = c.gust_mps / 1.5 if wind_speed_mps is None else wind_speed_mps
    msg.wind_speed_sd_mps = 0.15 * msg.wind_speed_mps
    msg.gust_speed_mps = c.gust_mps
    msg.wind_from_deg, msg.wind_from_sd_deg = wind_from_deg, 10.0
    msg.wind_quality = wind_quality
    msg.surface_state, msg.friction, msg.friction_sd = "wet", 0.5, 0.05
    msg.camber, msg.camber_sd = 0.02, 0.005
    msg.exposure, msg.critical_wind_speed_cap_mps = "flat", 80.0
    msg.candidate_speeds_kmh = [float(s) for s in c.speeds_kmh]
    risks = []
    for i, cls in enumerate(c.classes):
        for j, direction in enumerate(c.directions):
            k = len(c.speeds_kmh) - 1  # `risks` at the top candidate speed
            r = VehicleRisk(vehicle_class=cls, direction=direction, travel_bearing_deg=float(c.bearings_deg[i, j]),
                            vehicle_speed_kmh=float(c.speeds_kmh[k]), relative_wind_angle_deg=90.0,
                            yaw_angle_deg=30.0, effective_air_speed_mps=20.0)
            r.modes = [ModeRisk(name=mode, code=code, beta=float(c.beta[i, j, k, m]),
                                probability=float(ndtr(-c.beta[i, j, k, m])),
                                critical_wind_speed_mps=float(c.critical_mps[i, j, k, m]))
                       for m, (mode, code) in enumerate(zip(c.modes, c.mode_codes, strict=True))]
            r.governing_mode = c.mode_codes[int(np.argmin(c.beta[i, j, k]))]
            r.system_beta = float(np.min(c.beta[i, j, k]))
            r.system_probability = float(ndtr(-r.system_beta))
            risks.append(r)
    msg.risks = risks
    per_speed = c.beta.shape[:3]
    msg.candidate_modes, msg.candidate_mode_codes = list(c.modes), list(c.mode_codes)
    msg.candidate_beta = c.beta.ravel().tolist()
    msg.candidate_probability = ndtr(-c.beta).ravel().tolist()
    msg.candidate_critical_wind_speed_mps = c.critical_mps.ravel().tolist()
    msg.candidate_yaw_angle_deg = np.full(per_speed, 30.0).ravel().tolist()
    msg.candidate_effective_air_speed_mps = np.full(per_speed, 20.0).ravel().tolist()
    msg.candidate_governing_mode = np.asarray(c.mode_codes)[np.argmin(c.beta, axis=-1)].ravel().tolist()
    msg.candidate_system_beta = np.min(c.beta, axis=-1).ravel().tolist()
    msg.candidate_system_probability = ndtr(-np.min(c.beta, axis=-1)).ravel().tolist()
    return msg
