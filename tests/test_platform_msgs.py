"""windsafe_msgs: importable from the venv, serialisable, units in names (colcon: test_platform_colcon.py)."""

from __future__ import annotations

import math

from rclpy.serialization import deserialize_message, serialize_message
from windsafe_msgs.msg import (
    ModeRisk,
    RiskAssessment,
    RoadSurface,
    SpeedAdvisory,
    VehicleAdvice,
    VehicleRisk,
    WindObservation,
)


def test_messages_round_trip_through_cdr_with_units_and_constants():
    risk = VehicleRisk(vehicle_class="car", vehicle_speed_kmh=80.0, governing_mode=2,
                       modes=[ModeRisk(name="rollover", code=1, critical_wind_speed_mps=math.inf, beta=8.0),
                              ModeRisk(name="sideslip", code=2, critical_wind_speed_mps=21.5, beta=-0.3)])
    msg = RiskAssessment(station_id="s1", candidate_speeds_kmh=[40.0, 80.0], risks=[risk],
                         candidate_modes=["rollover", "sideslip"], candidate_mode_codes=[1, 2],
                         candidate_beta=[8.0, -0.3, 8.0, -0.5], candidate_governing_mode=[2, 2])
    back = deserialize_message(serialize_message(msg), RiskAssessment)
    assert [m.name for m in back.risks[0].modes] == ["rollover", "sideslip"]
    assert back.risks[0].modes[0].critical_wind_speed_mps == math.inf
    assert back.risks[0].governing_mode == back.risks[0].modes[1].code and VehicleRisk.MODE_NONE == 0
    assert list(back.candidate_speeds_kmh) == [40.0, 80.0] and list(back.candidate_beta) == [8.0, -0.3, 8.0, -0.5]
    assert list(back.candidate_modes) == ["rollover", "sideslip"] and list(back.candidate_governing_mode) == [2, 2]
    advice = SpeedAdvisory(advice=[VehicleAdvice(vehicle_class="car", level=VehicleAdvice.LEVEL_UNKNOWN_CLOSED,
                                                 max_speed_kmh=math.nan)])
    back = deserialize_message(serialize_message(advice), SpeedAdvisory).advice[0]
    assert back.level == VehicleAdvice.LEVEL_UNKNOWN_CLOSED and not hasattr(back, "closed")  # closed: level only
    invalid = WindObservation.QUALITY_STALE | WindObservation.QUALITY_STUCK | WindObservation.QUALITY_INSUFFICIENT
    assert invalid & WindObservation.QUALITY_INVALID_MASK == invalid
    assert not WindObservation.QUALITY_SIMULATED & WindObservation.QUALITY_INVALID_MASK
    surface = RoadSurface(state="ice", friction=math.nan, friction_sd=math.nan, source=RoadSurface.SOURCE_OPERATOR)
    back = deserialize_message(serialize_message(surface), RoadSurface)
    assert (back.state, back.source) == ("ice", RoadSurface.SOURCE_OPERATOR) and math.isnan(back.friction)


def test_every_field_that_carries_a_quantity_names_its_unit():
    units = ("_mps", "_kmh", "_deg", "_m", "_s", "_degc", "_hpa", "_count", "_id")
    plain = {"header", "quality", "wind_quality", "vehicle_class", "direction", "surface_state", "friction",
             "friction_sd", "camber", "camber_sd", "exposure", "risks", "advice", "closed", "level",
             "governing_mode", "reason", "sign_text", "valid_until", "station_id", "road_id", "surface_source", "state",
             "source"}
    for cls in (WindObservation, VehicleRisk, RiskAssessment, VehicleAdvice, SpeedAdvisory, RoadSurface):
        for name, kind in cls.get_fields_and_field_types().items():
            if name in plain or name.endswith(("_beta", "_probability")) or name in ("system_beta",):
                continue
            if kind in ("double", "float", "sequence<double>"):
                assert name.endswith(units), f"{cls.__name__}.{name} has no unit in its name"
