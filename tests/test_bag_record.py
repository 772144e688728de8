"""`windsafe record` as a real process over DDS: clean close, SIGKILL + reindex, splitting, third-party readers."""

from __future__ import annotations

import math
import shutil
import signal
import time
from pathlib import Path

import pytest
import yaml
from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from windsafe_msgs.msg import ModeRisk, RiskAssessment, SpeedAdvisory, VehicleAdvice, VehicleRisk, WindObservation

from tests.harness import wait_until
from tests.test_bag_writer import mcap_ros2_messages, rosbags_messages
from windsafe_ros.bag import BagReader
from windsafe_ros.bag.check import check_file
from windsafe_ros.bag.metadata import bag_files
from windsafe_ros.nodes.qos import ADVISORY_QOS, RISK_QOS, WIND_QOS

pytestmark = pytest.mark.timeout(180)


def wind(i: int) -> WindObservation:
    return WindObservation(station_id="r1", wind_speed_mps=float(i), gust_speed_mps=2.0 * i, sample_count=i,
                           air_temperature_degc=math.nan)


def risk(i: int) -> RiskAssessment:
    vr = VehicleRisk(vehicle_class="car", direction="north", system_beta=float(i),
                     modes=[ModeRisk(name="rollover", code=1, critical_wind_speed_mps=math.inf)])
    return RiskAssessment(station_id="r1", wind_speed_mps=float(i), risks=[vr], candidate_modes=["rollover"],
                          candidate_mode_codes=[1], candidate_critical_wind_speed_mps=[20.0, 30.0, math.inf],
                          candidate_speeds_kmh=[30.0, 60.0, 90.0])


def start_recorder(launch, out: Path, *extra: str):
    return launch.cli("record", "-o", str(out), "--namespace", "/r1", *extra)


def publishers_matched(ros, launch_proc, pubs, timeout=30.0):
    """Wait until the recorder has subscribed to every publisher (it discovers topics periodically)."""
    def subscribed(pub) -> bool:
        assert launch_proc.alive(), launch_proc.stderr_text()
        return pub.get_subscription_count() >= 1

    for pub in pubs:
        wait_until(lambda pub=pub: subscribed(pub), timeout, f"recorder subscribed to {pub.topic_name}")


def deep(qos: QoSProfile) -> QoSProfile:
    """`qos` with a history that holds the whole burst: past a publisher's KEEP_LAST depth (WIND_QOS 50, RISK_QOS 20)
    its writer drops the oldest unacknowledged message when the recorder falls behind under load (ci33: 199 of 200
    recorded), a loss in the test's publisher, not in the recorder."""
    return QoSProfile(depth=1000, reliability=qos.reliability, durability=qos.durability)


def test_record_sigint_closes_a_bag_every_reader_decodes(launch, ros, tmp_path):
    out = tmp_path / "bag"
    rec = start_recorder(launch, out)
    p_wind = ros.publisher("/r1/wind", WindObservation, deep(WIND_QOS))
    p_risk = ros.publisher("/r1/risk", RiskAssessment, deep(RISK_QOS))
    p_adv = ros.publisher("/r1/advisory", SpeedAdvisory, ADVISORY_QOS)
    publishers_matched(ros, rec, [p_wind, p_risk, p_adv])
    for i in range(200):
        p_wind.publish(wind(i))
        p_risk.publish(risk(i))
        if i % 50 == 0:
            p_adv.publish(SpeedAdvisory(station_id="r1", advice=[VehicleAdvice(vehicle_class="car",
                                                                               max_speed_kmh=float(i))]))
    for pub in (p_wind, p_risk, p_adv):
        assert pub.wait_for_all_acked(Duration(seconds=20))
    rec.signal(signal.SIGINT)
    assert rec.wait_exit(30) == 0, rec.stderr_text()
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts["/r1/wind"] == 200 and counts["/r1/risk"] == 200 and counts["/r1/advisory"] == 4
    assert "/diagnostics" in counts  # the default selection: the namespace plus /diagnostics
    qos = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]
           for t in meta["topics_with_message_count"]}
    # (DDS discovery does not carry the history depth: rmw reports 0, and rosbag2 records that too)
    assert qos["/r1/advisory"]["durability"] == "transient_local"
    assert qos["/r1/advisory"]["reliability"] == "reliable"
    assert qos["/r1/wind"]["reliability"] == "reliable" and qos["/r1/wind"]["durability"] == "volatile"
    for messages in (rosbags_messages(out), mcap_ros2_messages(out)):
        winds = [m for topic, _, m in messages if topic == "/r1/wind"]
        risks = [m for topic, _, m in messages if topic == "/r1/risk"]
        assert [m.sample_count for m in winds] == list(range(200))
        assert [m.risks[0].system_beta for m in risks] == [float(i) for i in range(200)]
        assert all(list(m.candidate_critical_wind_speed_mps) == [20.0, 30.0, math.inf] for m in risks)
        assert len([1 for topic, _, _ in messages if topic == "/diagnostics"]) == counts["/diagnostics"]


def readable_count(out: Path) -> int:
    """Messages a sequential reader finds in a copy of the live bag's files right now."""
    n = 0
    for path in bag_files(out):
        copy = out.parent / ("probe_" + path.name)
        shutil.copyfile(path, copy)
        n += sum(check_file(copy).counts.values())
        copy.unlink()
    return n


def test_sigkilled_recorder_is_readable_after_reindex(launch, ros, tmp_path):
    out = tmp_path / "bag"
    rec = start_recorder(launch, out, "--topics", "wind", "--flush-interval", "0.3")
    p_wind = ros.publisher("/r1/wind", WindObservation, deep(WIND_QOS))
    publishers_matched(ros, rec, [p_wind])
    for i in range(100):
        p_wind.publish(wind(i))
    assert p_wind.wait_for_all_acked(Duration(seconds=20))
    wait_until(lambda: readable_count(out) >= 100, 20, "the first 100 messages flushed to disk", period=0.1)
    for i in range(100, 130):
        p_wind.publish(wind(i))
    rec.signal(signal.SIGKILL)
    rec.wait_exit(10)
    assert not (out / "metadata.yaml").exists()
    res = launch.cli("bag", "reindex", str(out))
    assert res.wait_exit(60) == 0, res.stderr_text()
    got = [m.sample_count for topic, _, m in rosbags_messages(out) if topic == "/r1/wind"]
    assert got[:100] == list(range(100)) and got == list(range(len(got)))
    # ... and our own player publishes them all
    inbox = ros.subscribe("/p1/wind", WindObservation, QoSProfile(depth=1000))  # deep: the burst must fit
    play = launch.cli("replay", str(out), "--rate", "20", "--namespace-remap", "/r1:/p1",
                      "--wait-for-subscribers", "20")
    assert play.wait_exit(60) == 0, play.stderr_text()
    msgs = inbox.wait_for(lambda m: len(m) >= len(got), timeout=20)
    assert [m.sample_count for m in msgs] == got


@pytest.mark.wallclock
def test_record_splits_by_duration(launch, ros, tmp_path):
    out = tmp_path / "bag"
    rec = start_recorder(launch, out, "--topics", "wind", "--max-bag-duration", "0.5")
    p_wind = ros.publisher("/r1/wind", WindObservation, WIND_QOS)
    publishers_matched(ros, rec, [p_wind])
    t0 = time.monotonic()
    i = 0
    while time.monotonic() - t0 < 2.0:  # a stream of messages over 2 s of wall time
        p_wind.publish(wind(i))
        i += 1
        time.sleep(0.02)
    assert p_wind.wait_for_all_acked(Duration(seconds=20))
    rec.terminate()
    assert rec.popen.returncode == 0, rec.stderr_text()
    reader = BagReader(out)
    assert len(reader.paths) >= 3
    assert [m.sample_count for _, _, m in rosbags_messages(out)] == list(range(i))
    assert len(mcap_ros2_messages(out)) == i


def test_record_bad_parameter_is_one_line(launch, tmp_path):
    existing = tmp_path / "bag"
    existing.mkdir()
    (existing / "x").write_text("x")
    rec = start_recorder(launch, existing)
    assert rec.wait_exit(30) == 2
    lines = rec.stderr_text().strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and "not empty" in lines[0], lines


def test_unwritable_record_output_is_one_line_and_exit_2(launch, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")  # a folder cannot be made inside a file, whoever runs the test (root included)
    rec = start_recorder(launch, blocker / "bag")
    assert rec.wait_exit(30) == 2
    lines = rec.stderr_text().strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and "cannot write the bag" in lines[0], lines
