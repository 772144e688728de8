"""The whole graph as a deployment runs it: `windsafe run` in its own process, a plain rclpy subscriber in this one."""

from __future__ import annotations

import math
import os
import signal

import pytest
import yaml
from windsafe_msgs.msg import RiskAssessment, SpeedAdvisory, VehicleAdvice, WindObservation

from tests.harness import node_processes
from windsafe_ros.nodes.qos import ADVISORY_QOS, RISK_QOS, WIND_QOS

CLASSES = ["high_sided_lorry_empty", "car"]
SPEEDS = [30.0, 50.0, 70.0, 90.0]
#: what the risk node assesses: the ladder, the 10 km/h crawl and the line speeds (lorry 80, car 95)
ASSESSED = [10.0, 30.0, 50.0, 70.0, 80.0, 90.0, 95.0]


def site_file(tmp_path, station_id: str = "ws_test", **station) -> str:
    site = {
        "site": {"station_id": station_id, "road_id": "test_road"},
        "station": {
            "source": "sim://?mean_mps=15&from_deg=270&ti=0.15&seed=3",
            "sensor_height_m": 10.0,
            "averaging_window_s": 10.0,
            "publish_rate_hz": 2.0,
            **station,
        },
        "risk": {
            "road_bearing_deg": 0.0,
            "directions": ["northbound", "southbound"],
            "vehicle_classes": CLASSES,
            "candidate_speeds_kmh": SPEEDS,
        },
        # Long enough that advice outlives a silenced station while a late subscriber joins.
        "advisory": {"risk_timeout_s": 60.0},
    }
    path = tmp_path / "site.yaml"
    path.write_text(yaml.safe_dump(site))
    return str(path)


def stamp(msg) -> tuple[int, int]:
    return (msg.header.stamp.sec, msg.header.stamp.nanosec)


def test_run_publishes_every_type_under_the_station_namespace(launch, ros, tmp_path):
    graph = launch.cli("run", "--config", site_file(tmp_path))
    wind = ros.subscribe("/ws_test/wind", WindObservation, WIND_QOS)
    risk = ros.subscribe("/ws_test/risk", RiskAssessment, RISK_QOS)
    advice = ros.subscribe("/ws_test/advisory", SpeedAdvisory, ADVISORY_QOS)

    obs = wind.wait_for(lambda m: len(m) >= 2, timeout=60, what="two wind observations")[-1]
    assert obs.header.frame_id == "ws_test_anemometer" and obs.station_id == "ws_test"
    assert obs.sensor_height_m == 10.0 and obs.averaging_window_s == 10.0
    assert 5.0 < obs.wind_speed_mps < 30.0 and obs.gust_speed_mps >= obs.wind_speed_mps
    assert 0.0 <= obs.wind_from_deg < 360.0 and obs.sample_count > 0
    assert obs.quality & WindObservation.QUALITY_SIMULATED

    def valid(a: RiskAssessment) -> bool:  # the first windows have too few samples: published as unknown
        return not a.wind_quality & WindObservation.QUALITY_INVALID_MASK

    assessment = [a for a in risk.wait_for(lambda m: any(map(valid, m)), timeout=60, what="a valid assessment")
                  if valid(a)][-1]
    assert assessment.station_id == "ws_test" and assessment.road_id == "test_road"
    assert {(r.vehicle_class, r.direction) for r in assessment.risks} == {
        (c, d) for c in CLASSES for d in ("northbound", "southbound")
    }
    assert list(assessment.candidate_speeds_kmh) == ASSESSED
    assert len(assessment.candidate_beta) == len(CLASSES) * 2 * len(ASSESSED) * len(assessment.candidate_modes)
    bearings = {r.direction: r.travel_bearing_deg for r in assessment.risks}
    assert bearings == {"northbound": 0.0, "southbound": 180.0}
    for r in assessment.risks:  # a westerly wind is a crosswind to a north-south road
        assert 45.0 < r.relative_wind_angle_deg < 135.0
        roll = next(m for m in r.modes if m.name == "rollover")
        assert roll.critical_wind_speed_mps > 0.0 and math.isfinite(roll.beta)
        assert math.isclose(roll.probability, 0.5 * math.erfc(roll.beta / math.sqrt(2)), abs_tol=1e-6)

    def known(msg: SpeedAdvisory) -> bool:
        return bool(msg.advice) and all(
            a.level not in (VehicleAdvice.LEVEL_UNKNOWN, VehicleAdvice.LEVEL_UNKNOWN_CLOSED) for a in msg.advice)

    current = [m for m in advice.wait_for(lambda m: any(map(known, m)), timeout=60, what="known advice")
               if known(m)][-1]
    assert current.station_id == "ws_test"
    assert {(a.vehicle_class, a.direction) for a in current.advice} == {
        (c, d) for c in CLASSES for d in ("northbound", "southbound")
    }
    for a in current.advice:
        assert a.level in (VehicleAdvice.LEVEL_NONE, VehicleAdvice.LEVEL_ADVISORY, VehicleAdvice.LEVEL_RESTRICTED,
                           VehicleAdvice.LEVEL_CLOSED)
        closed = a.level in (VehicleAdvice.LEVEL_CLOSED, VehicleAdvice.LEVEL_UNKNOWN_CLOSED)
        assert closed or a.max_speed_kmh in ASSESSED[1:]
        assert a.sign_text
    assert graph.alive()


def test_a_late_subscriber_gets_the_current_advice_at_once(launch, ros, tmp_path):
    launch.cli("run", "--config", site_file(tmp_path))
    wind = ros.subscribe("/ws_test/wind", WindObservation, WIND_QOS)
    early = ros.subscribe("/ws_test/advisory", SpeedAdvisory, ADVISORY_QOS)
    early.wait_for(lambda m: len(m) >= 1, timeout=60, what="first advice")
    wind.wait_for(lambda m: len(m) >= 1, timeout=60, what="wind reaching this subscriber before the freeze")
    # Freeze the station (a dead one would be restarted by `windsafe run`): the last advice then stays current
    # for the advisory's risk timeout. Teardown SIGKILLs the frozen process with the rest.
    run = [p for p in launch.processes if p.label.endswith("run")][0]
    os.kill(_child_pid(run.pid, "station"), signal.SIGSTOP)
    settled = None
    while settled is None:  # observations in flight when the station froze may still arrive: settle on the last
        last_wind = stamp(wind.wait_for(lambda m: len(m) >= 1, timeout=20)[-1])
        early.wait_for(lambda m, s=last_wind: any(stamp(a) == s for a in m), timeout=20, what="advice from last wind")
        if stamp(wind.snapshot()[-1]) == last_wind:
            settled = last_wind

    late = ros.subscribe("/ws_test/advisory", SpeedAdvisory, ADVISORY_QOS)
    first = late.wait_for(lambda m: len(m) >= 1, timeout=10, what="latched advice for a late subscriber")[0]
    assert stamp(first) == settled
    assert [a.level for a in first.advice] == [a.level for a in early.snapshot()[-1].advice]


def _child_pid(parent: int, node: str) -> int:
    """The pid of `windsafe node NODE` started by process `parent`."""
    for pid, name in node_processes(parent).items():
        if name == node:
            return pid
    pytest.fail(f"no '{node}' node process under pid {parent}")


def test_sigterm_stops_every_node_of_the_graph(launch, ros, tmp_path):
    graph = launch.cli("run", "--config", site_file(tmp_path))
    advice = ros.subscribe("/ws_test/advisory", SpeedAdvisory, ADVISORY_QOS)
    advice.wait_for(lambda m: len(m) >= 1, timeout=60, what="advice")
    children = [_child_pid(graph.pid, n) for n in ("station", "risk", "advisory")]
    os.kill(graph.pid, signal.SIGTERM)
    assert graph.wait_exit(timeout=20) == 0
    for pid in children:
        assert not os.path.exists(f"/proc/{pid}") or _zombie(pid), f"node process {pid} still running"


def _zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def test_run_restarts_a_node_that_dies(launch, ros, tmp_path):
    graph = launch.cli("run", "--config", site_file(tmp_path))
    risk = ros.subscribe("/ws_test/risk", RiskAssessment, RISK_QOS)
    risk.wait_for(lambda m: len(m) >= 1, timeout=60, what="risk before the kill")
    old = _child_pid(graph.pid, "risk")
    os.kill(old, signal.SIGKILL)
    risk.wait_for(lambda m: _zombie(old) and len(m) >= 1, timeout=20)
    count = len(risk.snapshot())
    risk.wait_for(lambda m: len(m) >= count + 2, timeout=60, what="risk from the restarted node")
    assert _child_pid(graph.pid, "risk") != old
    assert "node 'risk' exited with status -9; restarting in 1 s" in graph.stderr_text()
    assert graph.alive()


def test_single_process_graph_publishes_advice(launch, ros, tmp_path):
    launch.cli("run", "--single-process", "--config", site_file(tmp_path, station_id="ws_single"))
    advice = ros.subscribe("/ws_single/advisory", SpeedAdvisory, ADVISORY_QOS)
    msg = advice.wait_for(lambda m: len(m) >= 1, timeout=60, what="advice from the single-process graph")[-1]
    assert len(msg.advice) == len(CLASSES) * 2


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["node", "risk", "--ros-args", "-p", "vehicle_classes:=[unicorn_bus]"], "unicorn_bus"),
        (["node", "station", "--ros-args", "-p", "sensor_height_m:=-3.0"], "sensor_height_m"),
        (["node", "risk", "--ros-args", "-p", "camber:=.nan"], "camber"),
        (["node", "advisory", "--ros-args", "-p", "no_such_parameter:=1"], "no_such_parameter"),
        (["node", "risk", "--ros-args", "--params-file", "/nonexistent/params.yaml"], "params"),
        (["node", "teleporter"], "unknown node"),
        (["run", "--config", "/nonexistent/site.yaml"], "cannot read site file"),
    ],
)
def test_bad_configuration_is_one_line_and_a_non_zero_exit(launch, args, fragment):
    proc = launch.cli(*args)
    assert proc.wait_exit(timeout=60) != 0
    err = [line for line in proc.stderr_text().splitlines() if "error" in line.lower()]
    assert len(err) == 1, proc.stderr_text()
    assert fragment in err[0]
    assert "Traceback" not in proc.stderr_text()


def test_bad_site_value_stops_run_with_the_nodes_error(launch, tmp_path):
    proc = launch.cli("run", "--config", site_file(tmp_path, publish_rate_hz=-1.0))
    assert proc.wait_exit(timeout=60) == 2
    assert "publish_rate_hz" in proc.stderr_text() and "Traceback" not in proc.stderr_text()
