"""The supervised node processes of one site or one corridor (`windsafe run`, `windsafe demo`).

A corridor (windsafe_ros.corridor) per_station is one Graph per site, as `windsafe run` of each site file; shared_risk
is one station process (and record, when the site has that section) per site in the site's namespace, plus one
corridor_risk process per risk node of the corridor file (each serving its sites) and one corridor_advisory process
in the corridor's namespace that serve every station's topics.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from windsafe_ros.cli.rundir import RunDir
from windsafe_ros.errors import ConfigError
from windsafe_ros.network import discovery
from windsafe_ros.site.config import Site
from windsafe_ros.site.corridor import SHARED_NODES, Corridor


class Graph:
    """The node processes of one site: started together, restarted when one dies, stopped together.

    A node that exits with status 2 has a configuration error that a restart cannot mend: the graph stops, except
    for the recorder (OPTIONAL_NODES), which never stops the advice: it is restarted after the longest back-off.
    Any other exit (a crash, a kill, a port still in use) restarts that node: at once (at the next poll) when it
    had run for a minute, else after a back-off of 1, 2, 4 ... 30 s (a crash loop), reset once it has run for a
    minute; meanwhile the advisory holds its advice for its risk timeout, then shows `unknown` (its fail-safe).
    Nodes get SIGTERM from the kernel when the supervisor dies (windsafe_ros.nodes.runner.die_with_supervisor); the
    parameter file lives in a locked run directory that the next run removes if this one was killed (rundir.py).
    """

    CONFIG_ERROR = 2
    #: nodes whose failure, configuration error or not, must not take the advice down
    OPTIONAL_NODES = ("record",)
    STABLE_S = 60.0
    MAX_BACKOFF_S = 30.0

    def __init__(self, site: Site) -> None:
        self.site = site
        self._dir = RunDir()
        params = site.write_params_file(self._dir.path / "params.yaml")
        self.ros_args = ["--ros-args", "-r", f"__ns:={site.namespace}", "--params-file", str(params)]
        # Discovery of the nodes: this host only (set at start), or the site's network section.
        discovery.apply(site.network, self._dir.path, os.environ)
        #: process name -> (node, ROS arguments)
        self.commands: dict[str, tuple[str, list[str]]] = {name: (name, self.ros_args) for name in site.nodes}
        self.procs: dict[str, subprocess.Popen] = {}
        self._started: dict[str, float] = {}
        self._backoff: dict[str, float] = {}
        self._restart_at: dict[str, float] = {}

    def select(self, only: list[str], skip: list[str]) -> list[str]:
        """Keep the processes named in `only` (all when empty) less those in `skip` (a corridor split over hosts);
        their names. ConfigError for a name that is not one of the graph's processes."""
        unknown = sorted((set(only) | set(skip)) - set(self.commands))
        if unknown:
            raise ConfigError(f"no process {', '.join(unknown)} in this corridor (its processes: "
                              f"{', '.join(self.commands)})")
        keep = [name for name in self.commands if (not only or name in only) and name not in skip]
        if not keep:
            raise ConfigError("--only and --skip leave no process to start")
        self.commands = {name: self.commands[name] for name in keep}
        return keep

    def _spawn(self, name: str) -> None:
        from windsafe_ros.nodes.runner import SUPERVISOR_ENV

        env = {**os.environ, SUPERVISOR_ENV: str(os.getpid())}
        # Started with SIGINT blocked (the mask is inherited through fork and exec): a terminal's Ctrl-C reaches the
        # whole process group, and a node still importing would print a KeyboardInterrupt traceback; the supervisor
        # stops its nodes with SIGTERM. Only this thread's mask changes, never the disposition: ignoring SIGINT for
        # the process while a node starts lost a Ctrl-C that the kernel gave to another thread (the demo ran on);
        # a blocked one waits for the supervisor's own handler.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        node, ros_args = self.commands[name]
        try:
            self.procs[name] = subprocess.Popen(
                [sys.executable, "-m", "windsafe_ros", "node", node, *ros_args], env=env)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        self._started[name] = time.monotonic()

    def start(self) -> None:
        for name in self.commands:
            self._spawn(name)

    def supervise(self) -> int | None:
        """Restart nodes that died; the exit status the whole graph must stop with, or None while it runs."""
        now = time.monotonic()
        for name, proc in self.procs.items():
            if name in self._restart_at:
                if now >= self._restart_at[name]:
                    del self._restart_at[name]
                    self._spawn(name)
                continue
            status = proc.poll()
            if status is None:
                continue
            optional = self.commands[name][0] in self.OPTIONAL_NODES
            if status == self.CONFIG_ERROR and not optional:  # the node has printed its one-line error
                return status
            ran = now - self._started[name]
            backoff = self.MAX_BACKOFF_S if status == self.CONFIG_ERROR else 0.0 if ran > self.STABLE_S else \
                min(max(1.0, 2 * self._backoff.get(name, 0.5)), self.MAX_BACKOFF_S)
            self._backoff[name] = backoff
            self._restart_at[name] = now + backoff
            advice = "; the advice goes on without it" if optional else ""
            print(f"windsafe run: node '{name}' exited with status {status}{advice}; restarting in {backoff:g} s",
                  file=sys.stderr, flush=True)
        return None

    #: how long a node that did not stop gets to write its threads' stacks (DUMP_SIGNAL) before the SIGKILL, s
    DUMP_WAIT_S = 0.5

    def stop(self, timeout: float = 10.0) -> None:
        """SIGTERM every node (rclpy shuts down cleanly on it; a node still starting just ends), then SIGKILL
        what is left after `timeout` s, each after DUMP_SIGNAL: its stderr then shows where it hung."""
        from windsafe_ros.nodes.runner import DUMP_SIGNAL

        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + timeout
        for name, proc in self.procs.items():
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.send_signal(DUMP_SIGNAL)
                try:
                    proc.wait(timeout=self.DUMP_WAIT_S)  # a node still starting ends on it
                    end = "ended"
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
                    end = "killed"
                print(f"windsafe run: node '{name}' did not stop within {timeout:g} s of SIGTERM; {end} (its "
                      f"threads' stacks on {DUMP_SIGNAL.name} above)", file=sys.stderr, flush=True)
        self._dir.close()


class Graphs:
    """Several Graphs supervised as one: a configuration error in any stops all of them."""

    def __init__(self, graphs: list[Graph]) -> None:
        self.graphs = graphs

    def start(self) -> None:
        for graph in self.graphs:
            graph.start()

    def supervise(self) -> int | None:
        for graph in self.graphs:
            status = graph.supervise()
            if status is not None:
                return status
        return None

    def stop(self, timeout: float = 10.0) -> None:
        for graph in self.graphs:
            graph.stop(timeout)


def shared_risk_graph(corridor: Corridor) -> Graph:
    """One Graph (one run directory, one discovery setting) with every process of a shared_risk corridor."""
    graph = Graph(corridor.sites[0])
    graph.commands = {}
    for site in corridor.sites:
        params = site.write_params_file(graph._dir.path / f"{site.station_id}.yaml")
        ros_args = ["--ros-args", "-r", f"__ns:={site.namespace}", "--params-file", str(params)]
        for node in site.nodes:
            if node not in ("risk", "advisory"):
                graph.commands[f"{site.station_id}/{node}"] = (node, ros_args)
    shared = corridor.write_shared_params_file(graph._dir.path / "corridor.yaml")
    shared_args = ["--ros-args", "-r", f"__ns:={corridor.namespace}", "--params-file", str(shared)]
    risk, advisory = SHARED_NODES
    for name in corridor.risk_nodes:  # one process per risk node, named by remapping (its parameters' key)
        graph.commands[f"{corridor.name}/{name}"] = (risk, [*shared_args, "-r", f"__node:={name}"])
    graph.commands[f"{corridor.name}/advisory"] = (advisory, shared_args)
    return graph


def corridor_graph(corridor: Corridor) -> Graph | Graphs:
    """The supervised processes of the corridor's deployment."""
    if corridor.deployment == "shared_risk":
        return shared_risk_graph(corridor)
    return Graphs([Graph(site) for site in corridor.sites])
