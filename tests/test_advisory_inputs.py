"""candidates_from_assessment reads a real RiskAssessment's slots and a plain object's attributes alike."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tests.synthetic import assessment_msg, make_candidates
from windsafe_ros.advisory.inputs import InvalidInput, candidates_from_assessment

SPEEDS = (10.0, 30.0, 50.0, 70.0, 90.0)
CLASSES = ("coach", "car", "motorhome")


def plain(msg):
    """A copy of a ROS message as nested SimpleNamespaces (no slots, no properties)."""
    if hasattr(type(msg), "get_fields_and_field_types"):
        return SimpleNamespace(**{f: plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()})
    if isinstance(msg, list):
        return [plain(m) for m in msg]
    return msg


def cases():
    rng = np.random.default_rng(7)
    for k in range(6):
        beta = rng.uniform(-1.0, 8.0, (3, 2, len(SPEEDS), 3))
        crit = np.where(rng.random(beta.shape) < 0.2, np.inf, rng.uniform(10.0, 50.0, beta.shape))
        c = make_candidates(beta, crit, gust_mps=float(rng.uniform(0.0, 35.0)), stamp_s=float(k), classes=CLASSES,
                            speeds_kmh=SPEEDS)
        yield c, assessment_msg(c)


def outcome(msg):
    try:
        return candidates_from_assessment(msg, 3.0)
    except InvalidInput as exc:
        return str(exc)


def test_real_and_plain_messages_give_the_same_candidates():
    for c, msg in cases():
        msg.risks[4].modes = list(reversed(msg.risks[4].modes))  # another order: looked up by name
        real, copy = outcome(msg), outcome(plain(msg))
        assert np.array_equal(real.beta, c.beta) and np.array_equal(real.critical_mps, c.critical_mps)
        for name in ("beta", "critical_mps", "speeds_kmh", "bearings_deg", "line_speed_kmh"):
            assert np.array_equal(getattr(real, name), getattr(copy, name)), name
        assert (real.classes, real.directions, real.modes, real.mode_codes, real.inputs) == (
            copy.classes, copy.directions, copy.modes, copy.mode_codes, copy.inputs)


def spoiled(field, change):
    """A spoiler that replaces one flat candidate array by `change` of its values (a list)."""
    return lambda m: setattr(m, field, change(list(getattr(m, field))))


@pytest.mark.parametrize("spoil, says", [
    (spoiled("candidate_beta", lambda v: v[:7] + [float("nan")] + v[8:]), "NaN in candidates"),
    (spoiled("candidate_system_beta", lambda v: v[:3] + [float("nan")] + v[4:]), "NaN in candidates"),
    (lambda m: setattr(m.risks[2], "modes", m.risks[2].modes[:2]), "are not"),
    (lambda m: setattr(m.risks[3], "direction", "up"), "risks are not"),
    (lambda m: setattr(m.risks[1].modes[0], "beta", float("nan")), "NaN in risks"),
    (spoiled("candidate_critical_wind_speed_mps", lambda v: v[:-1]), "not 90 (the candidate grid)"),
    (spoiled("candidate_yaw_angle_deg", lambda v: v + [1.0]), "not 30 (the candidate grid)"),
    (spoiled("candidate_modes", lambda v: [v[0], *v[:-1]]), "distinct modes"),
    (spoiled("candidate_mode_codes", lambda v: v[:-1]), "one code each"),
])
def test_real_and_plain_messages_refuse_alike(spoil, says):
    _, msg = next(cases())
    spoil(msg)
    real, copy = outcome(msg), outcome(plain(msg))
    assert isinstance(real, str) and says in real and real == copy
