"""The advisory reads accident modes from the message by name: order does not matter, a missing mode is invalid
input, and a mode the risk node adds reaches the candidates under its own name and code."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.synthetic import LADDER_KMH, assessment_msg, make_candidates
from windsafe_ros.advisory.advisor import Advisor
from windsafe_ros.advisory.config import AdvisoryConfig
from windsafe_ros.advisory.inputs import MODES, InvalidInput, candidates_from_assessment


def betas():
    return np.arange(2 * 2 * len(LADDER_KMH) * 3, dtype=float).reshape(2, 2, len(LADDER_KMH), 3) / 10.0


def msg_with_modes(beta, names, codes):
    """A RiskAssessment whose mode axis (candidates and risks) is `names` with `codes`, betas `beta`."""
    c = make_candidates(beta[..., :3], critical_mps=40.0)
    return assessment_msg(replace(c, beta=beta, critical_mps=np.full(beta.shape, 40.0), modes=tuple(names),
                                  mode_codes=tuple(codes)))


def test_modes_are_read_by_name_not_position():
    beta = betas()
    order = [2, 0, 1]
    msg = msg_with_modes(beta[..., order], [MODES[k] for k in order], [1 + k for k in order])
    msg.risks[3].modes = list(reversed(msg.risks[3].modes))  # one class-direction in yet another order
    c = candidates_from_assessment(msg, 0.0)
    assert c.modes == tuple(MODES[k] for k in order)
    for k, name in enumerate(c.modes):
        np.testing.assert_array_equal(c.beta[..., k], beta[..., MODES.index(name)])
    assert c.mode_codes == tuple(1 + MODES.index(n) for n in c.modes)
    plain = candidates_from_assessment(msg_with_modes(beta, MODES, range(1, 4)), 0.0)
    adv, other = Advisor(AdvisoryConfig()), Advisor(AdvisoryConfig())
    def advice(update):
        return [(a.level, str(a.max_speed_kmh), a.governing_mode, a.reason) for a in update.table]
    assert advice(adv.on_candidates(c)) == advice(other.on_candidates(plain))


def test_a_risk_missing_a_mode_is_invalid():
    msg = msg_with_modes(betas(), MODES, range(1, 4))
    msg.risks[2].modes = [m for m in msg.risks[2].modes if m.name != "sideslip"]
    with pytest.raises(InvalidInput, match="modes"):
        candidates_from_assessment(msg, 0.0)


def test_an_added_mode_reaches_the_decision_by_name():
    beta = np.concatenate([betas(), np.full(betas().shape[:3] + (1,), -1.0)], axis=-1)
    msg = msg_with_modes(beta, (*MODES, "front_axle_slip"), (1, 2, 3, 9))
    c = candidates_from_assessment(msg, 0.0)
    assert c.modes == (*MODES, "front_axle_slip") and c.mode_codes[-1] == 9
    adv = Advisor(AdvisoryConfig())
    out = adv.on_assessment(msg, 0.0)
    first = out.table[0]
    assert first.governing_mode == 9 and "front_axle_slip" in first.reason
