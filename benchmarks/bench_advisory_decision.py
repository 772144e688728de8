"""Advisory decision time for one update: 8 classes x 2 directions x 12 ladder steps x 3 modes (target < 1 ms).

Prints median and p99 (µs) of: the policy choice alone (policy.decide), the whole Advisor update (choice + hold/
hysteresis + fail-safe overlay + reasons + sign text + change records), the RiskAssessment -> arrays conversion
the node does first, both together, and a plain-Python-loop reference of the choice (the ratio shows what numpy
buys); then the advisory node's whole path per message, stage by stage in one process: deserialise (the serialised
RiskAssessment -> Python message, what rclpy does before the callback), convert (candidates_from_assessment),
update (Advisor.on_candidates), build (nodes.advisory.advisory_msg: SpeedAdvisory of 16 VehicleAdvice), sign
(HMAC, when a key is set) and publish (a real rclpy publisher), with the republish (timer) path: the node
sends its last signed message again; and, as the reference for a flat interface, the deserialisation of the same
numbers as one float64[] (std_msgs/Float64MultiArray).
Run: .venv/bin/python benchmarks/bench_advisory_decision.py
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from windsafe_ros.advisory.advisor import Advisor
from windsafe_ros.advisory.config import AdvisoryConfig
from windsafe_ros.advisory.inputs import candidates_from_assessment
from windsafe_ros.advisory.policy import CRAWL_SPEED_KMH, decide

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the hand-built inputs are test fixtures (tests/)
import record

from tests.synthetic import assessment_msg, make_candidates  # noqa: E402

N_CLASS, N_DIR, N_SPEED, REPEAT, N_NODE = 8, 2, 12, 2000, 500
CLASSES = ("high_sided_lorry_laden", "high_sided_lorry_empty", "articulated_hgv", "coach", "luton_van", "motorhome",
           "car", "car_with_caravan")
SPEEDS = tuple(float(s) for s in range(10, 130, 10))


def inputs(n: int) -> list:
    """n different updates: beta falling with speed and wind, U_crit falling with speed, gusts 5-30 m/s."""
    rng = np.random.default_rng(1)
    out = []
    for k in range(n):
        wind = 5.0 + 25.0 * (0.5 + 0.5 * np.sin(k / 40.0))
        base = rng.uniform(4.0, 9.0, (N_CLASS, N_DIR, 1, 3))
        beta = base - wind / 5.0 * np.linspace(0.5, 2.0, N_SPEED)[None, None, :, None]
        crit = rng.uniform(20.0, 45.0, (N_CLASS, N_DIR, 1, 3)) - 0.1 * np.asarray(SPEEDS)[None, None, :, None]
        out.append(make_candidates(beta, crit, gust_mps=1.5 * wind, stamp_s=float(k), classes=CLASSES,
                                   speeds_kmh=SPEEDS))
    return out


def reference_choice(c, targets, factors):
    """Plain loops over class, direction, speed and mode: the highest ladder index up to which every speed from the
    lowest qualifies and is above the crawl (policy.safe_run_choice, every other speed postable), -1 if none."""
    out = np.full((N_CLASS, N_DIR), -1)
    for i in range(N_CLASS):
        for j in range(N_DIR):
            for k in range(N_SPEED):
                if not all(c.beta[i, j, k, m] >= targets[i, m]
                           and (factors[m] == 0 or c.gust_mps * factors[m] < c.critical_mps[i, j, k, m])
                           for m in range(3)):
                    break
                if c.speeds_kmh[k] > CRAWL_SPEED_KMH:
                    out[i, j] = k
    return out


def timed(fn, items) -> np.ndarray:
    """Per-call times in µs of fn(item) over items."""
    out = np.empty(len(items))
    for n, item in enumerate(items):
        t = time.perf_counter()
        fn(item)
        out[n] = (time.perf_counter() - t) * 1e6
    return out


def node_stages(items: list, cfg: AdvisoryConfig) -> dict[str, np.ndarray]:
    """Per-message times (µs) of each stage of the advisory node's path, and of the republish path, over items."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(190 + os.getpid() % 10))  # no other graph hears the benchmark
    import rclpy
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Float64MultiArray
    from windsafe_msgs.msg import RiskAssessment

    from windsafe_ros.network.signing import Key, namespace_of, sign
    from windsafe_ros.nodes.advisory import advisory_msg
    from windsafe_ros.nodes.qos import ADVISORY_QOS

    wire = [serialize_message(assessment_msg(c)) for c in items]
    # the reference for a flat interface: the same numbers (every candidate's floats and its modes' three) as one
    # float64[] (std_msgs/Float64MultiArray), deserialised the same way
    probe = deserialize_message(wire[0], RiskAssessment)
    n_numbers = len(probe.candidate_system_beta) * (8 + 3 * len(probe.candidate_modes))
    flat = serialize_message(Float64MultiArray(data=np.linspace(0.0, 1.0, n_numbers).tolist()))
    key = Key("bench", bytes(range(32)))
    advisor = Advisor(cfg)
    rclpy.init()
    try:
        from windsafe_msgs.msg import SpeedAdvisory

        node = rclpy.create_node("bench_advisory", namespace="/bench_station")
        pub = node.create_publisher(SpeedAdvisory, "advisory", ADVISORY_QOS)
        ns = namespace_of(pub.topic_name)
        names = ("deserialise", "convert", "update", "build", "sign", "publish", "node path", "republish",
                 "flat reference")
        out = {name: np.empty(len(wire)) for name in names}
        for n, data in enumerate(wire):
            t0 = time.perf_counter()
            msg = deserialize_message(data, RiskAssessment)
            t1 = time.perf_counter()
            cands = candidates_from_assessment(msg, msg.header.stamp.sec)
            t2 = time.perf_counter()
            advisor.on_candidates(cands)
            t3 = time.perf_counter()
            adv = advisory_msg(advisor.table, "bench_station", "bench_road", False, cands.stamp_s, "bench")
            t4 = time.perf_counter()
            sign(adv, key, ns)
            t5 = time.perf_counter()
            pub.publish(adv)
            t6 = time.perf_counter()
            pub.publish(adv)  # the republish timer sends the last message again (AdvisoryNode._publish)
            t7 = time.perf_counter()
            deserialize_message(flat, Float64MultiArray)
            t8 = time.perf_counter()
            for name, a, b in zip(names, (t0, t1, t2, t3, t4, t5, t0, t6, t7), (t1, t2, t3, t4, t5, t6, t6, t7, t8),
                                  strict=True):
                out[name][n] = (b - a) * 1e6
        node.destroy_node()
    finally:
        rclpy.shutdown()
    return out


def main() -> None:
    cfg = AdvisoryConfig(relax_hold_s=30.0, risk_timeout_s=10.0)
    items = inputs(REPEAT)
    targets = cfg.beta_targets(CLASSES)
    every_step = replace(cfg, sign_step_kmh=0.0)  # the reference posts every candidate speed
    for c in items[:50]:  # the vectorised choice equals the reference
        assert np.array_equal(decide(c, every_step, targets).index, reference_choice(c, targets, cfg.gust_factors()))
    advisor, advisor2 = Advisor(cfg), Advisor(cfg)
    msgs = [assessment_msg(c) for c in items[:200]]
    results = {
        "policy.decide (choice, plain + hysteresis)": timed(lambda c: decide(c, cfg, targets), items),
        "Advisor.on_candidates (whole update)": timed(advisor.on_candidates, items),
        "candidates_from_assessment (msg -> arrays)": timed(lambda m: candidates_from_assessment(m, 0.0), msgs * 10),
        "Advisor.on_assessment (msg -> advice, node path)": timed(
            lambda m: Advisor.on_assessment(advisor2, m, m.header.stamp.sec), msgs * 10),
        "reference: plain Python loops (choice only)": timed(
            lambda c: reference_choice(c, targets, cfg.gust_factors()), items[:300]),
    }
    print(f"advisory decision, {N_CLASS} classes x {N_DIR} directions x {N_SPEED} steps x 3 modes, "
          f"{REPEAT} updates")
    ref = np.median(results["reference: plain Python loops (choice only)"])
    for name, t in results.items():
        print(f"  {name:46s} median {np.median(t):8.1f} µs   p99 {np.percentile(t, 99):8.1f} µs   "
              f"reference/median {ref / np.median(t):6.1f}x")
    for name in ("Advisor.on_candidates (whole update)", "Advisor.on_assessment (msg -> advice, node path)"):
        p99 = np.percentile(results[name], 99)
        print(f"target < 1000 µs per update: {name} p99 {p99:.0f} µs -> {'met' if p99 < 1000 else 'NOT met'}")
    update = results["Advisor.on_candidates (whole update)"]
    node = results["Advisor.on_assessment (msg -> advice, node path)"]
    stages = node_stages(items[:N_NODE], cfg)
    print(f"advisory node path per message, {N_NODE} messages (signed, published on a real rclpy publisher):")
    for name, t in stages.items():
        print(f"  {name:12s} median {np.median(t):8.1f} µs   p99 {np.percentile(t, 99):8.1f} µs")
    figures = {
        "update_median_us": np.median(update), "update_p99_us": np.percentile(update, 99),
        "node_path_median_us": np.median(node), "node_path_p99_us": np.percentile(node, 99),
        "reference_over_update": ref / np.median(update)}
    for name, t in stages.items():
        figures[f"stage_{name.replace(' ', '_')}_median_us"] = np.median(t)
        figures[f"stage_{name.replace(' ', '_')}_p99_us"] = np.percentile(t, 99)
    record.write("bench_advisory_decision", figures)


if __name__ == "__main__":
    main()
