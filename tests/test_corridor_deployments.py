"""A corridor's two deployments look the same to a consumer: the same topics, publishers, diagnostics names and
messages for the same wind, whether each station has its own risk and advisory node or one shared pair serves all."""

from __future__ import annotations

import math
import signal
from pathlib import Path

import pytest
import yaml
from windsafe_msgs.msg import RiskAssessment, RoadSurface, SpeedAdvisory, WindObservation

from tests.harness import node_processes, wait_until
from windsafe_ros.advisory.policy import LEVEL_UNKNOWN
from windsafe_ros.nodes.common import sec_to_stamp
from windsafe_ros.nodes.qos import ADVISORY_QOS, RISK_QOS, SURFACE_QOS, WIND_QOS
from windsafe_ros.site.corridor import load_corridor

STATIONS = ("cor_a", "cor_b", "cor_c")
CLASSES = ["high_sided_lorry_empty", "high_sided_lorry_laden", "luton_van", "car"]
# (mean, gust, from_deg, quality) per step: a gale, a calmer turn, then invalid wind (unknown at once)
STEPS = ((18.0, 27.0, 260.0, 0), (9.0, 13.0, 100.0, 0), (9.0, 13.0, 100.0, WindObservation.QUALITY_INSUFFICIENT))


def corridor_file(tmp_path: Path, deployment: str, source: str = "udp://127.0.0.1:0", risk_nodes: int = 1) -> Path:
    sites = [
        {"site": {"station_id": "cor_a"}, "station": {"source": source},
         "risk": {"road_bearing_deg": 350.0}},
        {"site": {"station_id": "cor_b"}, "station": {"source": source},
         "risk": {"road_bearing_deg": 80.0, "exposure": "embankment", "vehicle_classes": ["car", "luton_van"],
                  "directions": ["eastbound"], "surface_state": "dry"}},
        {"site": {"station_id": "cor_c"}, "station": {"source": source}, "risk": {"road_bearing_deg": 30.0}},
    ]
    body = {"corridor": {"name": "cor", "deployment": deployment, "sites": sites, "risk_nodes": risk_nodes,
                         "defaults": {
        "site": {"road_id": "A9"}, "risk": {"vehicle_classes": CLASSES, "surface_state": "wet", "camber": 0.02},
        "advisory": {"relax_hold_s": 0.0, "limit_hold_s": 0.0}}}}
    path = tmp_path / f"{deployment}_{risk_nodes}.yaml"
    path.write_text(yaml.safe_dump(body))
    return path


def leaves(msg, prefix: str = "") -> dict[str, object]:
    """Every field of a message as path -> value (nested messages and sequences flattened)."""
    if hasattr(msg, "get_fields_and_field_types"):
        out = {}
        for name in msg.get_fields_and_field_types():
            out.update(leaves(getattr(msg, name), f"{prefix}.{name}"))
        return out
    if isinstance(msg, list | tuple) or type(msg).__name__ == "array":
        out = {f"{prefix}#": len(msg)}
        for i, item in enumerate(msg):
            out.update(leaves(item, f"{prefix}[{i}]"))
        return out
    return {prefix: msg}


def same(a, b, path: str) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        beta = "beta" in path.rsplit(".", 1)[-1]  # a mode's, a system's or a candidate array's beta
        tol = 5e-3 if beta else 1e-9
        return math.isclose(a, b, rel_tol=tol, abs_tol=tol if beta else 1e-12) or (
            "probability" in path and math.isclose(a, b, rel_tol=0.05, abs_tol=1e-12))
    return a == b


def run_steps(launch, ros, corridor_path: Path, deployment: str) -> dict:
    """Start the deployment's risk and advisory side, feed STEPS to every station, return what a consumer sees."""
    corridor = load_corridor(corridor_path)
    procs = []
    if deployment == "per_station":
        for site in corridor.sites:
            params = site.write_params_file(corridor_path.parent / f"{site.station_id}.params.yaml")
            procs += [launch(node, namespace=site.namespace, params_file=params) for node in ("risk", "advisory")]
    else:
        params = corridor.write_shared_params_file(corridor_path.parent / f"{corridor_path.stem}.params.yaml")
        procs += [launch("corridor_risk", namespace=corridor.namespace, params_file=params,
                         ros_args=["-r", f"__node:={name}"]) for name in corridor.risk_nodes]
        procs.append(launch("corridor_advisory", namespace=corridor.namespace, params_file=params))
    diagnostics = ros.diagnostics()
    inbox = {s: (ros.subscribe(f"/{s}/risk", RiskAssessment, RISK_QOS),
                 ros.subscribe(f"/{s}/advisory", SpeedAdvisory, ADVISORY_QOS)) for s in STATIONS}
    pubs = {s: ros.publisher(f"/{s}/wind", WindObservation, WIND_QOS) for s in STATIONS}
    for pub in pubs.values():
        ros.wait_for_subscribers(pub, n=2, timeout=60)
    for risk_inbox, _ in inbox.values():
        ros.wait_for_publishers(risk_inbox, 1, timeout=60)  # RISK_QOS is volatile
    for s in STATIONS:  # the advisory side and this probe on every risk topic (discovery state, polled)
        wait_until(lambda s=s: ros.node.count_subscribers(f"/{s}/risk") >= 2, 60, f"/{s}/risk subscribed")
    seen: dict = {"risk": {}, "advice": {}}
    t0 = 1_800_000_000.0 + 1000.0 * len(corridor.risk_nodes) * (deployment == "shared_risk")  # relative stamps
    for k, (mean, gust, wind_from, quality) in enumerate(STEPS):
        stamp = sec_to_stamp(t0 + 10.0 * k)

        def at(msgs, st=stamp):
            return [m for m in msgs if m.header.stamp == st]

        todo = set(STATIONS)

        def answered(k=k, stamp=stamp, at=at, mean=mean, gust=gust, wind_from=wind_from, quality=quality,
                     todo=todo) -> bool:
            # Published again (same stamp, same numbers) until its advice arrives: a first message can be lost while
            # the risk node's writer still discovers the advisory's reader; an identical repeat changes nothing.
            for s in sorted(todo):
                msg = WindObservation(
                    station_id=s, sensor_height_m=10.0, wind_speed_mps=mean, gust_speed_mps=gust,
                    wind_from_deg=wind_from, wind_speed_sd_mps=0.15 * mean, wind_from_sd_deg=8.0,
                    averaging_window_s=60.0, sample_count=60, quality=quality, air_temperature_degc=8.0,
                    air_pressure_hpa=1000.0)
                msg.header.stamp, msg.header.frame_id = stamp, f"{s}_anemometer"
                pubs[s].publish(msg)
            for s in sorted(todo):
                risk, advice = inbox[s]
                if risk.arrives(at, 2.0) and advice.arrives(at, 2.0):
                    seen["risk"][s, k], seen["advice"][s, k] = at(risk.snapshot())[-1], at(advice.snapshot())[-1]
                    todo.discard(s)
            return not todo

        wait_until(answered, 60, f"advice for step {k} from every station", period=0.0)
    names = {"cor_a/risk: assessment", "cor_a/advisory: advice"}
    diagnostics.wait_for(lambda m: names <= {st.name for a in m for st in a.status}, timeout=30, what="statuses")
    seen["diagnostics"] = {st.name for a in diagnostics.snapshot() for st in a.status
                           if st.name.split("/")[0] in STATIONS}
    seen["publishers"] = {f"/{s}/{t}": ros.node.count_publishers(f"/{s}/{t}") for s in STATIONS
                          for t in ("risk", "advisory")}
    seen["t0"] = t0
    for proc in procs:
        proc.terminate()
    return seen


def test_consumers_cannot_tell_the_deployments_apart(launch, ros, tmp_path):
    """Per station, one shared risk node, and two shared risk processes (cor_a and cor_c on risk_1, cor_b on
    risk_2): every station's messages the same."""
    per = run_steps(launch, ros, corridor_file(tmp_path, "per_station"), "per_station")
    for risk_nodes in (1, 2):
        shared = run_steps(launch, ros, corridor_file(tmp_path, "shared_risk", risk_nodes=risk_nodes), "shared_risk")
        same_messages(per, shared)


def same_messages(per: dict, shared: dict) -> None:
    assert per["diagnostics"] == shared["diagnostics"]
    assert per["publishers"] == shared["publishers"] and set(per["publishers"].values()) == {1}
    shift = shared["t0"] - per["t0"]
    for kind in ("risk", "advice"):
        for key, want in per[kind].items():
            got, ref = leaves(shared[kind][key]), leaves(want)
            assert got.keys() == ref.keys(), key
            for path, value in ref.items():
                other = got[path]
                if path.endswith((".sec", ".nanosec")):  # the stamps, shifted by the runs' offset
                    continue
                if ".reason" in path or ".sign_text" in path:  # prose with rounded numbers in it
                    continue
                assert same(value, other, path), f"{kind} {key} {path}: per_station {value!r}, shared {other!r}"
            assert shared[kind][key].header.stamp.sec - want.header.stamp.sec == pytest.approx(shift, abs=1)
    levels = [{a.level for a in per["advice"]["cor_a", k].advice} for k in range(len(STEPS))]
    assert levels[0] != {LEVEL_UNKNOWN} and levels[2] == {LEVEL_UNKNOWN}  # the steps did change the advice


@pytest.mark.parametrize(("deployment", "risk_nodes", "processes"), [
    ("shared_risk", 1, ["corridor_advisory", "corridor_risk", "station", "station", "station"]),
    ("shared_risk", 2, ["corridor_advisory", "corridor_risk", "corridor_risk", "station", "station", "station"]),
    ("per_station", 1, ["advisory", "advisory", "advisory", "risk", "risk", "risk", "station", "station", "station"]),
])
def test_run_starts_the_processes_of_the_deployment(launch, ros, tmp_path, deployment, risk_nodes, processes):
    path = corridor_file(tmp_path, deployment, source="sim://?mean_mps=15&from_deg=270&seed=4", risk_nodes=risk_nodes)
    run = launch.cli("run", "--config", str(path))
    for s in STATIONS:
        ros.subscribe(f"/{s}/advisory", SpeedAdvisory, ADVISORY_QOS).wait_for(
            lambda m: any(a.level != LEVEL_UNKNOWN for msg in m for a in msg.advice), timeout=120,
            what=f"advice for {s}")
    assert sorted(node_processes(run.pid).values()) == processes
    run.signal(signal.SIGINT)
    assert run.wait_exit(30) == 0
    assert "did not stop" not in run.stderr_text()  # every node, the shared ones too, ends on its SIGTERM


def test_per_station_parameters_of_the_shared_risk_node_are_live_and_named(launch, ros, tmp_path):
    """`cor_a.surface_state` changes cor_a's next assessment and no other station's; a read-only one is refused
    with its per-station name, and the old value stays."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from tests.test_live_parameters import reply

    corridor = load_corridor(corridor_file(tmp_path, "shared_risk"))
    launch("corridor_risk", namespace="/cor", params_file=corridor.write_shared_params_file(tmp_path / "p.yaml"))
    params = AsyncParameterClient(ros.node, "/cor/risk")
    assert params.wait_for_services(timeout_sec=30.0)
    risk = {s: ros.subscribe(f"/{s}/risk", RiskAssessment, RISK_QOS) for s in ("cor_a", "cor_c")}
    pubs = {s: ros.publisher(f"/{s}/wind", WindObservation, WIND_QOS) for s in risk}
    for inbox in risk.values():
        ros.wait_for_publishers(inbox, 1, timeout=60)  # RISK_QOS is volatile

    def assess(t: float) -> dict[str, RiskAssessment]:
        for s, pub in pubs.items():
            ros.wait_for_subscribers(pub, 1, timeout=60)
            msg = WindObservation(station_id=s, sensor_height_m=10.0, wind_speed_mps=15.0, gust_speed_mps=21.0,
                                  wind_from_deg=270.0, wind_speed_sd_mps=2.0, wind_from_sd_deg=8.0,
                                  averaging_window_s=60.0, sample_count=60, air_temperature_degc=8.0,
                                  air_pressure_hpa=1000.0)
            msg.header.stamp = sec_to_stamp(t)
            ros.handshake(pub, msg, risk[s], lambda m: m.header.stamp == sec_to_stamp(t), what=f"{s}'s wind")
        return {s: [m for m in inbox.snapshot() if m.header.stamp == sec_to_stamp(t)][-1]
                for s, inbox in risk.items()}

    before = assess(1_800_000_000.0)
    assert {m.surface_state for m in before.values()} == {"wet"}
    ok = reply(params.set_parameters([Parameter("cor_a.surface_state", value="dry")])).results[0]
    assert ok.successful, ok.reason
    refused = reply(params.set_parameters([Parameter("cor_c.exposure", value="bridge_windward")])).results[0]
    assert not refused.successful and "cor_c.exposure" in refused.reason
    after = assess(1_800_000_010.0)
    assert after["cor_a"].surface_state == "dry" and after["cor_a"].friction > before["cor_a"].friction
    assert after["cor_c"].surface_state == "wet" and after["cor_c"].exposure == "flat"
    # the shared node announces each station's surface in force (latched: a reader joining now still gets it)
    in_force = {s: ros.subscribe(f"/{s}/surface/in_force", RoadSurface, SURFACE_QOS) for s in risk}
    dry = in_force["cor_a"].wait_for(lambda ms: [m for m in ms if m.state == "dry"], 30, "cor_a's dry in force")[-1]
    assert (dry.source, dry.friction) == (RoadSurface.SOURCE_PARAMETER, after["cor_a"].friction)
    wet = in_force["cor_c"].wait_for(lambda ms: ms, 30, "cor_c's surface in force")[-1]
    assert (wet.state, wet.source) == ("wet", RoadSurface.SOURCE_PARAMETER)


def test_per_station_parameters_of_the_shared_advisory_node_are_live(launch, ros, tmp_path):
    """`cor_a.valid_for_s` set on the shared advisory changes cor_a's next advice only; a bad value is refused
    under its per-station name."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from tests.test_live_parameters import reply

    corridor = load_corridor(corridor_file(tmp_path, "shared_risk"))
    params_file = corridor.write_shared_params_file(tmp_path / "p.yaml")
    for node in ("corridor_risk", "corridor_advisory"):
        launch(node, namespace="/cor", params_file=params_file)
    params = AsyncParameterClient(ros.node, "/cor/advisory")
    assert params.wait_for_services(timeout_sec=30.0)
    stations = ("cor_a", "cor_c")
    advice = {s: ros.subscribe(f"/{s}/advisory", SpeedAdvisory, ADVISORY_QOS) for s in stations}
    pubs = {s: ros.publisher(f"/{s}/wind", WindObservation, WIND_QOS) for s in stations}
    for s in stations:
        ros.wait_for_subscribers(pubs[s], 2, timeout=60)
        wait_until(lambda s=s: ros.node.count_subscribers(f"/{s}/risk") >= 1, 60, f"/{s}/risk subscribed")

    def valid_for(t: float) -> dict[str, float]:
        stamp, out = sec_to_stamp(t), {}

        def answered() -> bool:
            for s in set(stations) - set(out):  # again until answered (a first message may meet no match yet)
                msg = WindObservation(station_id=s, sensor_height_m=10.0, wind_speed_mps=12.0, gust_speed_mps=17.0,
                                      wind_from_deg=270.0, wind_speed_sd_mps=1.5, wind_from_sd_deg=8.0,
                                      averaging_window_s=60.0, sample_count=60, air_temperature_degc=8.0,
                                      air_pressure_hpa=1000.0)
                msg.header.stamp = stamp
                pubs[s].publish(msg)
            for s in set(stations) - set(out):
                if advice[s].arrives(lambda ms: any(m.header.stamp == stamp for m in ms), 2.0):
                    got = [m for m in advice[s].snapshot() if m.header.stamp == stamp][-1]
                    out[s] = got.advice[0].valid_until.sec - t
            return len(out) == len(stations)

        wait_until(answered, 60, f"advice stamped {t} from {stations}", period=0.0)
        return out

    before = valid_for(1_800_000_000.0)
    ok = reply(params.set_parameters([Parameter("cor_a.valid_for_s", value=before["cor_a"] + 100.0)])).results[0]
    assert ok.successful, ok.reason
    bad = reply(params.set_parameters([Parameter("cor_c.gust_safety_factor", value=0.5)])).results[0]
    assert not bad.successful and "cor_c.gust_safety_factor" in bad.reason
    after = valid_for(1_800_000_100.0)
    assert after["cor_a"] == pytest.approx(before["cor_a"] + 100.0, abs=1.0)
    assert after["cor_c"] == pytest.approx(before["cor_c"], abs=1.0)


def test_a_corridor_split_over_two_runs_advises_every_station(launch, ros, tmp_path):
    """`--skip cor/risk_2` in one `windsafe run`, `--only cor/risk_2` in another (as on two hosts, joined by DDS):
    every station's advice arrives, cor_b's from the second run's risk node; a process name not in the corridor is
    a one-line error with status 2."""
    path = corridor_file(tmp_path, "shared_risk", source="sim://?mean_mps=15&from_deg=270&seed=4", risk_nodes=2)
    bad = launch.cli("run", "--config", str(path), "--only", "cor/risk_9")
    assert bad.wait_exit(60) == 2 and "cor/risk_9" in bad.stderr_text()
    assert "Traceback" not in bad.stderr_text()
    first = launch.cli("run", "--config", str(path), "--skip", "cor/risk_2")
    wait_until(lambda: sorted(node_processes(first.pid).values()) == ["corridor_advisory", "corridor_risk",
                                                                      "station", "station", "station"],
               60, "the first run's processes")
    second = launch.cli("run", "--config", str(path), "--only", "cor/risk_2")
    for s in STATIONS:
        ros.subscribe(f"/{s}/advisory", SpeedAdvisory, ADVISORY_QOS).wait_for(
            lambda m: any(a.level != LEVEL_UNKNOWN for msg in m for a in msg.advice), timeout=120,
            what=f"advice for {s}")
    assert list(node_processes(second.pid).values()) == ["corridor_risk"]
    wait_until(lambda: [(p.node_namespace, p.node_name) for p in ros.node.get_publishers_info_by_topic(
        "/cor_b/risk")] == [("/cor", "risk_2")], 30, "/cor_b/risk published by /cor/risk_2 only")
    for run in (second, first):
        run.signal(signal.SIGINT)
        assert run.wait_exit(30) == 0
        assert "did not stop" not in run.stderr_text()
