"""Integrity-check throughput: `bag info`'s file check (every record and CRC) and `bag verify` (plus decoding).

Writes a bag of N RiskAssessment messages of the size the risk node publishes (2 classes x 2 directions x 9
candidate speeds x 3 modes) with the recorder's defaults (zstd, 768 KiB chunks), then times, over several
repeats, the sequential check of the file (what `bag info` and `replay` do before anything else) and the full
verify (check + every message deserialized with the bag's schema). Prints medians and the spread (min..max) in
MB/s of message data and messages/s.
Run: .venv/bin/python benchmarks/bench_bag_verify.py [--messages 5000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import record

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the hand-built inputs are test fixtures (tests/)


def risk_bytes() -> bytes:
    """One serialized RiskAssessment shaped like the risk node's (tests/synthetic.py builds it)."""
    from rclpy.serialization import serialize_message

    from tests.synthetic import assessment_msg, make_candidates

    return serialize_message(assessment_msg(make_candidates(
        [2.1, 5.0, 3.0], [28.0, math.inf, 35.0], classes=("high_sided_lorry_laden", "car"),
        speeds_kmh=(20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)), station_id="bench"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    from windsafe_ros.bag import BagWriter, qos_profile
    from windsafe_ros.bag.check import check_file
    from windsafe_ros.bag.verify import verify_bag

    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "bench"
        data = risk_bytes()
        with BagWriter(folder) as w:
            w.add_topic("/bench/risk", "windsafe_msgs/msg/RiskAssessment", [qos_profile()])
            for i in range(args.messages):
                w.write("/bench/risk", data, 1_768_453_200_000_000_000 + i * 1_000_000)
        path = folder / "bench_0.mcap"
        size_mb = path.stat().st_size / 1e6
        data_mb = args.messages * len(data) / 1e6  # what is checked: zstd makes the file much smaller
        for key, label, run in (("check", "check (bag info, replay)", lambda: check_file(path)),
                                ("verify", "verify (check + decode)", lambda: verify_bag(folder))):
            times = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                run()
                times.append(time.perf_counter() - t0)
            med = statistics.median(times)
            print(f"{label}: {args.messages} messages of {len(data)} B ({data_mb:.1f} MB, file {size_mb:.2f} MB): "
                  f"median {med:.3f} s = {data_mb / med:.1f} MB/s of messages, {args.messages / med:,.0f} msg/s "
                  f"(min {min(times):.3f} s, max {max(times):.3f} s, {args.repeats} runs)")
            figures |= {f"{key}_median_s": med, f"{key}_msg_per_s": args.messages / med}
    record.write("bench_bag_verify", figures | {"messages": args.messages})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
