"""Recorder throughput: RiskAssessment-sized messages from another process, counted in the bag.

A publisher process sends N serialized RiskAssessment messages shaped like the risk node's (2 classes x
2 directions risks, x 9 candidate speeds x 3 modes candidates) on RISK_QOS at a paced target rate; `windsafe record`
records them; after SIGINT the bag is counted. Loss = N - count. Also printed: the publish-to-receive latency
(bag log time minus publish time), median and p99, and the rate actually achieved by the publisher.
Target (issue 6): >= 5,000 messages/s without loss. Run: .venv/bin/python benchmarks/bench_bag_recorder.py
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import record

PUBLISHER = textwrap.dedent("""
    import sys, time
    import rclpy
    from rclpy.duration import Duration
    from windsafe_msgs.msg import RiskAssessment
    from windsafe_ros.nodes.qos import RISK_QOS
    n, rate = int(sys.argv[1]), float(sys.argv[2])
    rclpy.init(); node = rclpy.create_node("bench_risk_pub", namespace="/bench")
    pub = node.create_publisher(RiskAssessment, "risk", RISK_QOS)
    sys.path.insert(0, sys.argv[3])  # benchmarks/: the integrity-check benchmark's message
    from bench_bag_verify import risk_bytes
    data = risk_bytes()
    print(f"size {len(data)}", flush=True)
    while pub.get_subscription_count() < 1:
        time.sleep(0.01)
    time.sleep(0.5)
    t0 = time.perf_counter()
    for i in range(n):
        target = t0 + i / rate
        while time.perf_counter() < target:
            pass
        pub.publish(data)
    dt = time.perf_counter() - t0
    pub.wait_for_all_acked(Duration(seconds=30))
    print(f"published {n} in {dt:.3f} s", flush=True)
""")


def run(n: int, rate: float, env: dict[str, str], tmp: Path) -> dict:
    """One run: recorder + publisher; returns counts, rates and latencies."""
    from windsafe_ros.bag import BagReader

    bag = tmp / f"bench_rec_{int(rate)}"
    rec = subprocess.Popen([sys.executable, "-m", "windsafe_ros", "record", "-o", str(bag), "--namespace", "/bench",
                            "--topics", "risk"], env=env, stderr=subprocess.PIPE, text=True)
    here = str(Path(__file__).resolve().parent)
    pub = subprocess.run([sys.executable, "-c", PUBLISHER, str(n), str(rate), here], env=env, capture_output=True,
                         text=True, timeout=600)
    rec.send_signal(signal.SIGINT)
    rec.wait(timeout=60)
    lines = pub.stdout.split("\n")
    size = int(lines[0].split()[1])
    pub_s = float(lines[1].split()[3])
    msgs = list(BagReader(bag).messages(["/bench/risk"]))
    lat_ms = np.array([(m.log_time_ns - m.publish_time_ns) / 1e6 for m in msgs])
    return {"size": size, "count": len(msgs), "pub_rate": n / pub_s, "lat_median": float(np.median(lat_ms)),
            "lat_p99": float(np.percentile(lat_ms, 99))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=30000)
    ap.add_argument("--rates", type=float, nargs="+", default=[5000.0, 10000.0, 20000.0])
    args = ap.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", str(210 + os.getpid() % 10)),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    ok, figures = True, {}
    with tempfile.TemporaryDirectory() as tmp:
        for rate in args.rates:
            r = run(args.messages, rate, env, Path(tmp))
            lost = args.messages - r["count"]
            print(f"recorder at target {rate:.0f} msg/s ({r['size']} B RiskAssessment): published at "
                  f"{r['pub_rate']:.0f} msg/s, {r['count']}/{args.messages} in the bag, lost {lost}; "
                  f"DDS send-to-receive median {r['lat_median']:.2f} ms p99 {r['lat_p99']:.2f} ms")
            ok &= lost == 0 if rate <= 5000 else True
            figures[f"lost_at_{rate:.0f}_per_s"] = lost
    record.write("bench_bag_recorder", figures | {"messages": args.messages})
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
