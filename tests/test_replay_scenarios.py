"""Replay regression: each scenario bag's `wind` through freshly launched risk and advisory nodes, at 1x and 10x.

The three scenarios of one rate replay at the same time, each on its own ROS domain with its own nodes, player and
probe (a module-scoped fixture per rate): at 1x a replay waits the bag's whole duration, so running them one after
the other cost the sum of the three.

The fresh nodes get the site parameters the bag was recorded with (bags/sites/NAME.yaml) and run on the bag's
/clock (use_sim_time). The player paces on their `risk` and `advisory` (--pace-topic): unpaced, /clock runs at the
rate whatever the risk node can do, and on a loaded host at x10 it fell 10 s of sim time behind; the advisory, which
takes the wind straight from the player, then had the stuck wind before the assessments of the 10 s before it and,
fail-safe, advised unknown for them (or timed out the silent risk node). Their output must match what the bag
recorded:
- RiskAssessment: one per recorded assessment, matched by header stamp; wind inputs, betas, probabilities and
  critical wind speeds of every VehicleRisk and candidate within the tolerances below (the computation is
  deterministic, the tolerances only absorb floating-point noise), governing modes equal.
- SpeedAdvisory: the same advice state (per class and direction: level, max speed, governing mode) after
  every recorded input stamp, i.e. the same advice sequence.
- Time: the bag's timeline is the scenario's, so every replayed advice is valid at its own sim time (the /clock
  the probe had received when the advice arrived is before its valid_until) and not stamped after it.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from windsafe_msgs.msg import RiskAssessment, SpeedAdvisory

from tests.harness import DomainLease, Inbox, Launcher, Process, RosProbe
from windsafe_ros.bag import BagReader
from windsafe_ros.nodes.qos import CLOCK_QOS
from windsafe_ros.site.config import load_site

BAGS = Path(__file__).resolve().parent.parent / "bags"
SCENARIOS = ("winter_storm", "gust_front", "sensor_failure")

# Tolerances (absolute): accident index beta, probabilities, critical wind speeds (m/s), wind inputs (m/s, deg).
BETA_TOL = 1e-6
PROBABILITY_TOL = 1e-9
CRITICAL_SPEED_TOL_MPS = 1e-6
WIND_TOL = 1e-9
RISK_FIELDS = ("wind_speed_mps", "wind_speed_sd_mps", "gust_speed_mps", "wind_from_deg", "wind_from_sd_deg",
               "friction", "friction_sd", "camber", "camber_sd")
MODES = ("rollover", "sideslip", "rotation")

pytestmark = pytest.mark.timeout(240)


def stamp(msg) -> float:
    return round(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, 6)


def close(a: float, b: float, tol: float) -> bool:
    """Equal within tol; inf equals inf of the same sign, NaN equals NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= tol


def risk_differences(rec: RiskAssessment, got: RiskAssessment) -> list[str]:
    """Human-readable differences between a recorded and a replayed assessment (empty when they agree)."""
    out = [f"{f}: {getattr(rec, f)} != {getattr(got, f)}" for f in RISK_FIELDS
           if not close(getattr(rec, f), getattr(got, f), WIND_TOL)]
    out += [f"wind_quality {rec.wind_quality} != {got.wind_quality}"] if rec.wind_quality != got.wind_quality else []
    a, b = rec.risks, got.risks
    if len(a) != len(b):
        return [*out, f"risks: {len(a)} != {len(b)} entries"]
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        key = f"risks[{i}] {x.vehicle_class}/{x.direction}@{x.vehicle_speed_kmh}"
        if (x.vehicle_class, x.direction, x.governing_mode) != (y.vehicle_class, y.direction, y.governing_mode):
            out.append(f"{key}: class/direction/mode differ")
        checks = [(x, y, "system_beta", BETA_TOL), (x, y, "system_probability", PROBABILITY_TOL)]
        xm, ym = ({m.name: m for m in r.modes} for r in (x, y))
        if set(xm) != set(ym):
            out.append(f"{key}: modes {sorted(xm)} != {sorted(ym)}")
            continue
        for mode in MODES:
            checks += [(xm[mode], ym[mode], f, tol) for f, tol in (
                ("beta", BETA_TOL), ("probability", PROBABILITY_TOL),
                ("critical_wind_speed_mps", CRITICAL_SPEED_TOL_MPS))]
        out += [f"{key} {f}: {getattr(p, f)} != {getattr(q, f)}" for p, q, f, tol in checks
                if not close(getattr(p, f), getattr(q, f), tol)]
    for f in ("candidate_speeds_kmh", "candidate_modes", "candidate_mode_codes", "candidate_governing_mode"):
        if list(getattr(rec, f)) != list(getattr(got, f)):
            out.append(f"{f}: {list(getattr(rec, f))} != {list(getattr(got, f))}")
    for f, tol in (("candidate_beta", BETA_TOL), ("candidate_probability", PROBABILITY_TOL),
                   ("candidate_critical_wind_speed_mps", CRITICAL_SPEED_TOL_MPS),
                   ("candidate_system_beta", BETA_TOL), ("candidate_system_probability", PROBABILITY_TOL)):
        x, y = list(getattr(rec, f)), list(getattr(got, f))
        if len(x) != len(y):
            out.append(f"{f}: {len(x)} != {len(y)} numbers")
            continue
        out += [f"{f}[{i}]: {p} != {q}" for i, (p, q) in enumerate(zip(x, y, strict=True)) if not close(p, q, tol)]
    return out


def advice_state(msg: SpeedAdvisory) -> tuple:
    """What a sign shows: per class and direction the level, closure, max speed and governing mode."""
    return tuple(sorted((a.vehicle_class, a.direction, int(a.level),
                         None if math.isnan(a.max_speed_kmh) else round(a.max_speed_kmh, 6), int(a.governing_mode))
                        for a in msg.advice))


def states_by_stamp(msgs: list[SpeedAdvisory]) -> dict[float, tuple]:
    """The advice state after each input stamp (the last advisory published with that stamp)."""
    out: dict[float, tuple] = {}
    for m in msgs:
        out[stamp(m)] = advice_state(m)
    return out


def to_ns(t) -> int:
    return t.sec * 1_000_000_000 + t.nanosec


def subscribe_with_clock(ros, topic: str, msg_type: type, qos) -> Inbox:
    """(message, sim time in ns) pairs: the last /clock the probe received before each message (one thread)."""
    latest: list[int | None] = [None]
    ros.node.create_subscription(Clock, "/clock", lambda c: latest.__setitem__(0, to_ns(c.clock)), CLOCK_QOS)
    inbox = Inbox(topic)
    ros.node.create_subscription(msg_type, topic, lambda m: inbox._add((m, latest[0])), qos)
    return inbox


def recorded(name: str) -> tuple[BagReader, str, list[RiskAssessment], list[SpeedAdvisory]]:
    bag = BagReader(BAGS / name)
    ns = load_site(BAGS / "sites" / f"{name}.yaml").namespace
    risks = [deserialize_message(m.data, RiskAssessment) for m in bag.messages([f"{ns}/risk"])]
    advice = [deserialize_message(m.data, SpeedAdvisory) for m in bag.messages([f"{ns}/advisory"])]
    return bag, ns, risks, advice


def params_file(name: str, ns: str, path: Path) -> Path:
    """A --params-file giving the fresh risk and advisory nodes in namespace `ns` the scenario's parameters."""
    site = load_site(BAGS / "sites" / f"{name}.yaml")
    shared = {"station_id": site.station_id, "road_id": site.road_id}
    data = {f"{ns}/{node}": {"ros__parameters": {**shared, **site.sections.get(node, {})}}
            for node in ("risk", "advisory")}
    # the bags were recorded by cold solves (bags/make_bags.py sets warm_start false): replayed cold they
    # reproduce to floating-point noise; a warm replay agrees within 1e-4 where |beta| <= 4 (docs/warm_start.md)
    data[f"{ns}/risk"]["ros__parameters"]["warm_start"] = False
    path.write_text(yaml.safe_dump(data))
    return path


@dataclass
class Replay:
    """One scenario's replay in flight: the recorded messages, the probe's inboxes and the player process."""

    name: str
    rate: float
    duration_s: float
    rec_risks: list[RiskAssessment]
    rec_advice: list[SpeedAdvisory]
    risk_in: Inbox
    adv_in: Inbox
    play: Process


def start_replay(stack: contextlib.ExitStack, workdir: Path, name: str, rate: float, failed) -> Replay:
    """Fresh risk and advisory nodes on a domain of their own, then the player of the bag's wind onto them."""
    bag, rec_ns, rec_risks, rec_advice = recorded(name)
    assert rec_risks and rec_advice, f"bag {name} lacks risk or advisory messages"
    lease = DomainLease()
    stack.callback(lease.release)
    launch = Launcher(lease.domain, workdir)
    stack.callback(lambda: launch.close(failed=failed()))
    ros = RosProbe(lease.domain)
    stack.callback(ros.close)
    ns = f"/replay_{name}"
    pf = params_file(name, ns, workdir / "params.yaml")
    risk_in = ros.subscribe(f"{ns}/risk", RiskAssessment, QoSProfile(depth=1000))
    adv_in = subscribe_with_clock(ros, f"{ns}/advisory", SpeedAdvisory, QoSProfile(depth=1000))
    launch("risk", namespace=ns, params_file=pf, sim_time=True)
    launch("advisory", namespace=ns, params_file=pf, sim_time=True)
    node = ros.node
    inbox_ready = lambda: (node.count_publishers(f"{ns}/risk") >= 1  # noqa: E731
                           and node.count_subscribers(f"{ns}/risk") >= 2
                           and node.count_publishers(f"{ns}/advisory") >= 1)
    risk_in.wait_for(lambda _: inbox_ready(), timeout=90, what="risk and advisory nodes in the graph")
    play = launch.cli("replay", str(bag.folder), "--rate", str(rate), "--topics", f"{rec_ns}/wind",
                      "--namespace-remap", f"{rec_ns}:{ns}", "--wait-for-subscribers", "60",
                      "--subscribers", "2", "--clock-subscribers", "3", "--delay", "1",
                      "--pace-topic", f"{ns}/risk", f"{ns}/advisory")
    return Replay(name, rate, bag.duration_ns / 1e9, rec_risks, rec_advice, risk_in, adv_in, play)


# x10: three risk nodes solving ten assessments a second each, against the bag's clock: a wall-clock rate
@pytest.fixture(scope="module", params=[1.0, pytest.param(10.0, marks=pytest.mark.wallclock)], ids=["x1", "x10"])
def replays(request, tmp_path_factory) -> dict[str, Replay]:
    """Every scenario replaying at one rate, concurrently; the tests only read what arrives."""
    failed_before = request.session.testsfailed
    with contextlib.ExitStack() as stack:
        yield {name: start_replay(stack, tmp_path_factory.mktemp(f"{name}_x{request.param:g}"), name, request.param,
                                  lambda: request.session.testsfailed > failed_before)
               for name in SCENARIOS}


@pytest.mark.parametrize("name", SCENARIOS)
def test_replay_reproduces_recorded_risk_and_advice(replays, name):
    r = replays[name]
    rec_risks, rec_advice, risk_in, adv_in, play = r.rec_risks, r.rec_advice, r.risk_in, r.adv_in, r.play
    assert play.wait_exit(r.duration_s / r.rate + 90) == 0, play.stderr_text()
    assert "warning" not in play.stderr_text(), play.stderr_text()

    want = {stamp(m): m for m in rec_risks}
    got_risks = risk_in.wait_for(lambda msgs: set(want) <= {stamp(m) for m in msgs}, timeout=60,
                                 what=f"an assessment for each of the {len(want)} recorded stamps")
    got = {stamp(m): m for m in got_risks}
    diffs = [f"{s}: {d}" for s, m in want.items() for d in risk_differences(m, got[s])]
    assert not diffs, "\n".join(diffs[:20])

    rec_states = states_by_stamp(rec_advice)
    last = max(rec_states)
    timed = adv_in.wait_for(lambda pairs: any(stamp(m) == last for m, _ in pairs), timeout=60,
                            what="the advice on the last recorded stamp")
    replay_msgs = [m for m, _ in timed]
    got_states = states_by_stamp(replay_msgs)
    common = [s for s in sorted(rec_states) if s >= min(want)]
    missing = [s for s in common if s not in got_states]
    assert not missing, f"no replayed advice for stamps {missing[:10]}"
    mismatch = [(s, rec_states[s], got_states[s]) for s in common if rec_states[s] != got_states[s]]
    reasons = {stamp(m): m.advice[0].reason if m.advice else "" for m in replay_msgs}
    assert not mismatch, f"advice differs at {len(mismatch)} stamps:\n" + "\n".join(
        f"{s}: recorded {a}\n   replayed {b}\n   reason {reasons[s]!r}" for s, a, b in mismatch[:5])

    on_clock = [(m, t) for m, t in timed if t is not None and stamp(m) >= min(want)]
    assert len(on_clock) >= len(common), "advice arrived before any /clock"
    expired = [(stamp(m), a.vehicle_class, a.direction, to_ns(a.valid_until) / 1e9, t / 1e9)
               for m, t in on_clock for a in m.advice if to_ns(a.valid_until) <= t]
    assert not expired, f"advice expired at its own sim time (stamp, class, direction, valid_until, sim): {expired[:5]}"
    ahead = [(stamp(m), t / 1e9) for m, t in on_clock if to_ns(m.header.stamp) > t]
    assert not ahead, f"advice stamped after its own sim time (stamp, sim): {ahead[:5]}"
