"""Fail-safe and outputs of the pure Advisor: unknown data, fallback, recovery, change records, sign text."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from windsafe_msgs.msg import VehicleAdvice, WindObservation

from tests.synthetic import LADDER_KMH, assessment_msg, make_candidates
from windsafe_ros.advisory.advisor import Advisor
from windsafe_ros.advisory.config import AdvisoryConfig
from windsafe_ros.advisory.inputs import MODES, InvalidInput, candidates_from_assessment, wind_problem
from windsafe_ros.advisory.log import ChangeLog, read_log
from windsafe_ros.advisory.policy import (
    LEVEL_ADVISORY,
    LEVEL_CLOSED,
    LEVEL_NONE,
    LEVEL_RESTRICTED,
    LEVEL_UNKNOWN,
    LEVEL_UNKNOWN_CLOSED,
)
from windsafe_ros.advisory.signs import load_templates
from windsafe_ros.contract import QUALITY_INVALID_MASK, observation_problem
from windsafe_ros.errors import ConfigError

LORRY, CAR = "high_sided_lorry_laden", "car"


def lorry_limited_to(speed_kmh: float | None, t: float, car_beta: float = 6.0):
    """Candidates where the lorry qualifies up to `speed_kmh` (None = nowhere) and the car everywhere."""
    beta = np.full((2, 2, len(LADDER_KMH), 3), car_beta)
    ladder = np.array(LADDER_KMH)
    beta[0] = np.where(ladder <= (speed_kmh if speed_kmh is not None else -1), 6.0, 1.0)[None, :, None]
    return make_candidates(beta, stamp_s=t)


def entry(update_or_table, cls=LORRY, direction="northbound"):
    table = getattr(update_or_table, "table", update_or_table)
    return next(a for a in table if a.vehicle_class == cls and a.direction == direction)


def test_levels_and_sign_text():
    adv = Advisor(AdvisoryConfig(relax_hold_s=0, limit_hold_s=0.0, sign_step_kmh=0.0))  # every candidate speed
    cases = [(100.0, LEVEL_NONE), (70.0, LEVEL_ADVISORY), (40.0, LEVEL_RESTRICTED), (None, LEVEL_CLOSED)]
    for t, (speed, level) in enumerate(cases):
        a = entry(adv.on_candidates(lorry_limited_to(speed, t)))
        assert a.level == level
        assert a.closed == (speed is None)
        assert (math.isnan(a.max_speed_kmh) if speed is None else a.max_speed_kmh == speed)
    a = entry(adv.on_candidates(lorry_limited_to(40.0, 10)))
    assert a.sign_text == "HIGH-SIDED VEHICLES MAX 40 km/h — CROSSWIND"
    assert entry(adv.table, CAR).level == LEVEL_NONE


def test_invalid_wind_quality_goes_unknown_with_fallback_and_recovers():
    adv = Advisor(AdvisoryConfig(relax_hold_s=600, limit_hold_s=0.0, fallback_speed_kmh=40.0))
    adv.on_candidates(lorry_limited_to(100.0, 0))
    bad = assessment_msg(lorry_limited_to(100.0, 1), wind_quality=WindObservation.QUALITY_STUCK)
    u = adv.on_assessment(bad, 1.0)
    assert u.status_changed
    lorry, car = entry(u), entry(u, CAR)
    assert lorry.level == car.level == LEVEL_UNKNOWN
    assert lorry.max_speed_kmh == 40.0 and not lorry.closed  # vulnerable: fallback speed
    assert car.max_speed_kmh == 100.0 and not car.closed  # not vulnerable: keeps its (held) advice
    assert lorry.sign_text == "HIGH-SIDED VEHICLES MAX 40 km/h — WIND DATA UNAVAILABLE"
    assert "stuck" in lorry.reason.lower() or "quality" in lorry.reason
    u = adv.on_assessment(assessment_msg(lorry_limited_to(100.0, 2)), 2.0)
    assert u.status_changed and entry(u).level == LEVEL_NONE and entry(u).max_speed_kmh == 100.0


def test_simulated_bit_alone_is_not_invalid():
    adv = Advisor(AdvisoryConfig())
    u = adv.on_assessment(assessment_msg(lorry_limited_to(100.0, 0), wind_quality=512), 0.0)
    assert adv.unknown is None and entry(u).level == LEVEL_NONE


def test_fallback_never_relaxes_a_stricter_held_advice():
    adv = Advisor(AdvisoryConfig(fallback_speed_kmh=40.0))
    adv.on_candidates(lorry_limited_to(None, 0))  # lorry closed
    adv.on_candidates(lorry_limited_to(20.0, 1))  # would relax: held closed by the hold time
    u = adv.on_timeout(5.0, 12.0)
    assert entry(u).closed and entry(u).level == LEVEL_UNKNOWN_CLOSED
    assert entry(u).sign_text == "HIGH-SIDED VEHICLES PROHIBITED — WIND DATA UNAVAILABLE"


def test_fallback_zero_means_closed():
    adv = Advisor(AdvisoryConfig(fallback_speed_kmh=0.0))
    adv.on_candidates(lorry_limited_to(100.0, 0))
    u = adv.on_invalid(1.0, "test")
    assert entry(u).closed and math.isnan(entry(u).max_speed_kmh) and not entry(u, CAR).closed


def test_unknown_does_not_let_the_hold_run_on():
    adv = Advisor(AdvisoryConfig(relax_hold_s=30, limit_hold_s=0.0, risk_timeout_s=15))
    adv.on_candidates(lorry_limited_to(40.0, 0))
    for t in (10, 20):
        adv.on_candidates(lorry_limited_to(100.0, t))
    adv.on_invalid(25, "stuck")
    for t in (30, 40, 50):  # evidence restarts at t=30: 30 s later is t=60
        assert entry(adv.on_candidates(lorry_limited_to(100.0, t))).max_speed_kmh == 40.0
    assert entry(adv.on_candidates(lorry_limited_to(100.0, 60))).max_speed_kmh == 100.0


def test_before_any_data_configured_classes_are_unknown_with_fallback():
    adv = Advisor(AdvisoryConfig(), classes=(LORRY, CAR), directions=("northbound", "southbound"))
    assert len(adv.table) == 4 and all(a.level == LEVEL_UNKNOWN for a in adv.table)
    assert entry(adv.table).max_speed_kmh == 40.0 and math.isnan(entry(adv.table, CAR).max_speed_kmh)
    assert entry(adv.table, CAR).sign_text == "CAUTION — WIND DATA UNAVAILABLE"


@pytest.mark.parametrize("field, value", [
    ("wind_speed_mps", math.nan), ("wind_speed_mps", -4.0), ("gust_speed_mps", math.inf),
    ("wind_speed_sd_mps", -0.1), ("wind_from_sd_deg", math.nan), ("wind_from_deg", 400.0), ("wind_from_deg", -1.0),
    ("sensor_height_m", 0.0),
])
def test_wind_the_risk_node_rejects_makes_the_advice_unknown(field, value):
    # one check of an observation's numbers (contract.observation_problem) serves the risk node, which drops
    # the message, and the advisory, which goes unknown on it: neither can accept what the other refuses
    good = dict(wind_speed_mps=12.0, gust_speed_mps=18.0, wind_speed_sd_mps=2.0, wind_from_deg=270.0,
                wind_from_sd_deg=10.0, sensor_height_m=10.0)
    assert wind_problem(WindObservation(**good)) is None and observation_problem(WindObservation(**good)) is None
    bad = WindObservation(**{**good, field: value})
    assert field in observation_problem(bad)
    assert field in wind_problem(bad)
    stale = WindObservation(**good, quality=WindObservation.QUALITY_STALE)
    assert "quality" in wind_problem(stale) and observation_problem(stale) is None  # the bits are the caller's


def test_wind_problem_holds_until_a_newer_assessment():
    adv = Advisor(AdvisoryConfig())
    adv.on_candidates(lorry_limited_to(100.0, 0))
    adv.on_wind_problem(10.0, "NaN in wind")
    assert entry(adv.on_candidates(lorry_limited_to(100.0, 9))).level == LEVEL_UNKNOWN  # older data
    assert entry(adv.on_candidates(lorry_limited_to(100.0, 10))).level == LEVEL_UNKNOWN  # from the same wind
    assert entry(adv.on_candidates(lorry_limited_to(100.0, 11))).level == LEVEL_NONE


@pytest.mark.parametrize("field", ["wind_speed_mps", "gust_speed_mps", "friction", "camber_sd"])
def test_nan_in_assessment_scalars_is_invalid(field):
    msg = assessment_msg(lorry_limited_to(100.0, 0))
    setattr(msg, field, math.nan)
    with pytest.raises(InvalidInput, match=field):
        candidates_from_assessment(msg, 0.0)


@pytest.mark.parametrize("where", ["candidates", "risks"])
def test_nan_in_any_vehicle_risk_is_invalid(where):
    msg = assessment_msg(lorry_limited_to(100.0, 0))
    if where == "risks":
        next(m for m in msg.risks[3].modes if m.name == "rotation").probability = math.nan
    else:
        probabilities = list(msg.candidate_probability)
        probabilities[3 * len(msg.candidate_modes) + list(msg.candidate_modes).index("rotation")] = math.nan
        msg.candidate_probability = probabilities
    adv = Advisor(AdvisoryConfig())
    assert entry(adv.on_assessment(msg, 0.0)).level == LEVEL_UNKNOWN
    assert "NaN" in adv.unknown


def test_malformed_grid_is_invalid():
    msg = assessment_msg(lorry_limited_to(100.0, 0))
    msg.candidate_beta = list(msg.candidate_beta)[:-1]
    with pytest.raises(InvalidInput, match="candidate_beta holds"):
        candidates_from_assessment(msg, 0.0)
    msg = assessment_msg(lorry_limited_to(100.0, 0))
    msg.candidate_speeds_kmh = list(reversed(msg.candidate_speeds_kmh))
    with pytest.raises(InvalidInput, match="ascending"):
        candidates_from_assessment(msg, 0.0)


def test_message_round_trip_keeps_the_arrays():
    c = lorry_limited_to(50.0, 3.25)
    back = candidates_from_assessment(assessment_msg(c), 3.25)
    assert np.array_equal(back.beta, c.beta) and np.array_equal(back.critical_mps, c.critical_mps)
    assert back.classes == c.classes and back.directions == c.directions
    assert np.array_equal(back.bearings_deg, c.bearings_deg)


def test_constants_match_the_messages():
    assert QUALITY_INVALID_MASK == WindObservation.QUALITY_INVALID_MASK
    assert (LEVEL_NONE, LEVEL_ADVISORY, LEVEL_RESTRICTED, LEVEL_CLOSED, LEVEL_UNKNOWN, LEVEL_UNKNOWN_CLOSED) == (
        VehicleAdvice.LEVEL_NONE, VehicleAdvice.LEVEL_ADVISORY, VehicleAdvice.LEVEL_RESTRICTED,
        VehicleAdvice.LEVEL_CLOSED, VehicleAdvice.LEVEL_UNKNOWN, VehicleAdvice.LEVEL_UNKNOWN_CLOSED)


def test_change_records_carry_reason_beta_per_mode_and_inputs(tmp_path):
    adv = Advisor(AdvisoryConfig(relax_hold_s=0, limit_hold_s=0.0, sign_step_kmh=0.0))
    adv.on_candidates(lorry_limited_to(100.0, 0))
    u = adv.on_candidates(lorry_limited_to(60.0, 1))
    assert [(r["vehicle_class"], r["direction"]) for r in u.changes] == [(LORRY, "northbound"), (LORRY, "southbound")]
    r = u.changes[0]
    assert r["from"] == {"level": "none", "max_speed_kmh": 100.0}
    assert r["to"] == {"level": "advisory", "max_speed_kmh": 60.0}
    assert r["examined_speed_kmh"] == 70.0 and r["criterion"] == "beta" and r["beta"]["rollover"] == 1.0
    assert r["critical_wind_speed_mps"]["rollover"] == "inf"
    assert r["beta_target"] == dict(zip(MODES, AdvisoryConfig().beta_targets([LORRY])[0].tolist(), strict=True))
    assert "70 km/h fails" in r["reason"]
    assert adv.on_candidates(lorry_limited_to(60.0, 2)).changes == ()  # same advice: no record
    path = tmp_path / "log" / "advice.jsonl"
    path.parent.mkdir()
    path.write_text('{"earlier": 1}\n')
    log = ChangeLog(path)
    for rec in u.changes:
        log.write(rec)
    log.close()
    lines = path.read_text().splitlines()
    assert json.loads(lines[0]) == {"earlier": 1} and len(lines) == 3  # appended, nothing lost
    assert read_log(path)[1]["to"]["max_speed_kmh"] == 60.0


def test_unwritable_log_and_bad_templates_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="log_path"):
        ChangeLog(tmp_path)  # a directory
    bad = tmp_path / "signs.yaml"
    bad.write_text("templates: {none: '', advisory: '{nope}'}\n")
    with pytest.raises(ConfigError, match="sign_templates"):
        load_templates(bad)
    full = {k: "X {speed}" for k in ("none", "advisory", "restricted", "closed", "unknown_speed", "unknown_closed")}
    full["unknown"] = "{speeed}"
    bad.write_text(json.dumps({"templates": full}))
    with pytest.raises(ConfigError, match="unknown"):
        load_templates(bad)
