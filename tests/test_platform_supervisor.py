"""`windsafe run` as a supervisor that can itself die (issue 10, failure 5): its nodes die with it, the next run
removes what a killed one left behind, and a port still in use is a fault to retry, not a configuration error."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from windsafe_msgs.msg import SpeedAdvisory, WindObservation

from tests.harness import wait_until
from windsafe_ros.nodes.qos import ADVISORY_QOS, WIND_QOS

NODE_EXIT_S = 5.0  # the bound: no node process left this long after the supervisor's SIGKILL


def site_file(tmp_path: Path, source: str) -> str:
    site = {
        "site": {"station_id": "ws_sup", "road_id": "test_road"},
        "station": {"source": source, "averaging_window_s": 10.0, "publish_rate_hz": 2.0, "min_samples": 2},
        "risk": {"road_bearing_deg": 0.0, "directions": ["northbound"], "vehicle_classes": ["car"],
                 "candidate_speeds_kmh": [50.0, 90.0]},
    }
    path = tmp_path / "site.yaml"
    path.write_text(yaml.safe_dump(site))
    return str(path)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stat(pid: int) -> list[str] | None:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None


def running(pid: int) -> bool:
    stat = _stat(pid)
    return stat is not None and stat[0] != "Z"


def children(parent: int) -> dict[str, int]:
    """node name -> pid of the `windsafe node NAME` processes whose parent is `parent`."""
    out = {}
    for entry in filter(str.isdigit, os.listdir("/proc")):
        stat = _stat(int(entry))
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                argv = f.read().split(b"\0")
        except OSError:
            continue
        if stat is not None and int(stat[1]) == parent and b"node" in argv:
            out[argv[argv.index(b"node") + 1].decode()] = int(entry)
    return out


@pytest.fixture
def orphans():
    """Pids a test expects to be gone; any still running at teardown are killed (the test has failed then)."""
    pids: list[int] = []
    yield pids
    for pid in pids:
        if running(pid):
            os.kill(pid, signal.SIGKILL)


def test_sigkill_of_run_leaves_no_node_and_the_next_run_removes_its_folder(launch, ros, tmp_path, orphans):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {"TMPDIR": str(tmp)}
    site = site_file(tmp_path, "sim://?mean_mps=12&from_deg=270&seed=2")
    first = launch.cli("run", "--config", site, env=env)
    advice = ros.subscribe("/ws_sup/advisory", SpeedAdvisory, ADVISORY_QOS)
    advice.wait_for(lambda m: len(m) >= 1, timeout=90, what="advice from the first run")
    nodes = children(first.pid)
    assert set(nodes) == {"station", "risk", "advisory"}
    orphans.extend(nodes.values())
    assert len(list(tmp.rglob("params.yaml"))) == 1

    os.kill(first.pid, signal.SIGKILL)  # the supervisor alone, not its process group
    assert first.wait_exit(timeout=10) == -signal.SIGKILL
    wait_until(lambda: not any(map(running, nodes.values())), NODE_EXIT_S,
               f"node processes {nodes} ended after the SIGKILL of their supervisor")

    second = launch.cli("run", "--config", site, env=env)
    n = len(advice.snapshot())
    advice.wait_for(lambda m: len(m) > n, timeout=90, what="advice from the second run")
    params = list(tmp.rglob("params.yaml"))
    assert len(params) == 1 and f"run-{second.pid}" in str(params[0]), params
    assert "removed the leftovers of a killed run" in second.stderr_text()


def test_a_new_run_stops_the_orphaned_nodes_of_a_killed_one(launch, ros, tmp_path, orphans):
    # A node that cannot act on its parent-death signal (stopped here) keeps the instrument's port; the next run
    # must stop it instead of failing on "Address already in use".
    port = free_udp_port()
    env = {"TMPDIR": str(tmp_path)}
    site = site_file(tmp_path, f"udp://127.0.0.1:{port}")
    first = launch.cli("run", "--config", site, env=env)
    wind = ros.subscribe("/ws_sup/wind", WindObservation, WIND_QOS)
    wind.wait_for(lambda m: len(m) >= 1, timeout=90, what="the first run's station")
    station = children(first.pid)["station"]
    orphans.append(station)
    os.kill(station, signal.SIGSTOP)
    wait_until(lambda: _stat(station)[0] == "T", 10, "station stopped")
    os.kill(first.pid, signal.SIGKILL)
    first.wait_exit(timeout=10)

    second = launch.cli("run", "--config", site, env=env)
    launch.cli("simulate", "--to", f"udp://127.0.0.1:{port}", "--mean-mps", "14", "--rate-hz", "4")
    wind.wait_for(lambda m: any(o.sample_count > 0 for o in m), timeout=90,
                  what="wind measured by the second run's station on the same port")
    assert not running(station)
    cleanup = [line for line in second.stderr_text().splitlines() if "removed the leftovers" in line]
    assert cleanup and "orphaned node process(es)" in cleanup[0] and str(station) in cleanup[0], cleanup
    assert second.alive()


def test_a_port_in_use_is_retried_not_a_configuration_error(launch, ros, tmp_path):
    squatter = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    squatter.bind(("127.0.0.1", 0))
    port = squatter.getsockname()[1]
    try:
        graph = launch.cli("run", "--config", site_file(tmp_path, f"udp://127.0.0.1:{port}"),
                           env={"TMPDIR": str(tmp_path)})
        retry = "node 'station' exited with status 1; restarting in"
        wait_until(lambda: retry in graph.stderr_text() or not graph.alive(), 90, "station failing to bind")
        assert graph.alive(), graph.stderr_text()
        err = graph.stderr_text()
        bind_error = [line for line in err.splitlines() if "windsafe node station: error:" in line]
        assert bind_error and "Address already in use" in bind_error[0], err
        assert "Traceback" not in err
    finally:
        squatter.close()
    wind = ros.subscribe("/ws_sup/wind", WindObservation, WIND_QOS)
    launch.cli("simulate", "--to", f"udp://127.0.0.1:{port}", "--mean-mps", "14", "--rate-hz", "4")
    wind.wait_for(lambda m: any(o.sample_count > 0 for o in m), timeout=90,
                  what="wind once the port is free again")
    assert graph.alive()


def test_ctrl_c_while_the_nodes_start_stops_the_graph_without_a_traceback(launch, tmp_path):
    # A terminal's Ctrl-C goes to the whole process group: supervisor and nodes still importing their modules.
    graph = launch.cli("run", "--config", site_file(tmp_path, "sim://?seed=5"), env={"TMPDIR": str(tmp_path)})
    wait_until(lambda: len(children(graph.pid)) == 3 or not graph.alive(), 60, "three node processes")
    nodes = children(graph.pid)
    graph.signal(signal.SIGINT)
    assert graph.wait_exit(timeout=30) == 0
    assert "Traceback" not in graph.stderr_text() and "KeyboardInterrupt" not in graph.stderr_text()
    assert not any(map(running, nodes.values()))


class _Dead:
    """A node process that has exited with status 1 (a crash or a kill)."""

    def poll(self) -> int:
        return 1


def test_restart_is_immediate_after_a_stable_run_and_backs_off_in_a_crash_loop(monkeypatch):
    from windsafe_ros.cli import supervisor

    clock = [1000.0]
    step = 0.125                                 # the supervisor's poll period here (exact in binary)
    monkeypatch.setattr(supervisor.time, "monotonic", lambda: clock[0])
    graph = object.__new__(supervisor.Graph)     # no processes, no run directory: supervise() alone
    graph._backoff, graph._restart_at = {}, {}
    graph.procs, graph._started = {"station": _Dead()}, {"station": clock[0] - supervisor.Graph.STABLE_S - 1.0}
    graph.commands = {"station": ("station", [])}  # the node each process runs (the recorder is optional)
    spawned: list[float] = []

    def spawn(name: str) -> None:                # the new process dies at once: a crash loop
        spawned.append(clock[0])
        graph.procs[name], graph._started[name] = _Dead(), clock[0]

    graph._spawn = spawn
    while len(spawned) < 5 and clock[0] < 1100.0:
        assert graph.supervise() is None
        clock[0] += step
    seen_dead = [1000.0] + [t + step for t in spawned[:-1]]    # each death is seen at the poll after it
    delays = [t - d for t, d in zip(spawned, seen_dead, strict=True)]
    assert delays == [step, 1.0, 2.0, 4.0, 8.0]  # after a stable run at the next poll, then 1, 2, 4 ... s


def test_a_node_writes_every_threads_stack_on_the_dump_signal_and_runs_on(launch, ros):
    from windsafe_ros.nodes.runner import DUMP_SIGNAL

    station = launch("station", namespace="/ws_dump", params={"source": "sim://?seed=6"})
    wind = ros.subscribe("/ws_dump/wind", WindObservation, WIND_QOS)
    wind.wait_for(lambda m: len(m) > 0, timeout=60, what="the station's first observation")
    station.signal(DUMP_SIGNAL)
    wait_until(lambda: "most recent call first" in station.stderr_text(), 20, "the threads' stacks on stderr")
    assert "station" in station.stderr_text() and station.alive()  # the stacks name the node's code; it runs on
    seen = len(wind.snapshot())
    wind.wait_for(lambda m: len(m) > seen, timeout=30, what="an observation after the dump")


class _Stuck:
    """A node process that ignores SIGTERM: every wait times out until it is killed."""

    def __init__(self) -> None:
        self.sent: list[int] = []

    def poll(self) -> int | None:
        return -9 if signal.SIGKILL in self.sent else None

    def send_signal(self, sig: int) -> None:
        self.sent.append(sig)

    def kill(self) -> None:
        self.sent.append(signal.SIGKILL)

    def wait(self, timeout: float | None = None) -> int:
        if self.poll() is None:
            raise subprocess.TimeoutExpired("node", timeout)
        return -9


def test_stop_asks_a_node_that_hangs_for_its_stacks_before_the_kill(capsys):
    from windsafe_ros.cli import supervisor
    from windsafe_ros.nodes.runner import DUMP_SIGNAL

    graph = object.__new__(supervisor.Graph)  # no processes started, no run directory: stop() alone
    stuck = _Stuck()
    graph.procs, graph._dir = {"station": stuck}, SimpleNamespace(close=lambda: None)
    graph.stop(timeout=0.05)
    assert stuck.sent == [signal.SIGTERM, DUMP_SIGNAL, signal.SIGKILL]
    err = capsys.readouterr().err
    assert "node 'station' did not stop within 0.05 s of SIGTERM; killed" in err and DUMP_SIGNAL.name in err
