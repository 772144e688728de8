"""What the corridor's shared nodes add to WindsafeNode: per-station parameters `<station_id>.<name>` declared from a
single-station node's PARAMS, a view of them per station, and one /diagnostics status per station under the name
that station's own node would have (`<station_id>/risk: assessment`), all published in one DiagnosticArray."""

from __future__ import annotations

import inspect
import re
from collections import Counter
from dataclasses import replace
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType

from windsafe_ros.errors import ConfigError
from windsafe_ros.nodes.common import Diagnostics, Param, Params, WindsafeNode, diagnostic_name

_ROS_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
STATIONS = Param("stations", [], "Station ids this node serves; each station's parameters are '<station_id>.<name>'",
                 fixed_because="the topics of every station are created at start-up; restart the node to change it")


class StationParams:
    """One station's values of a shared node's parameters: `view.road_bearing_deg` reads `<station>.road_bearing_deg`
    (live values included); names not per station (the corridor-wide ones) are the node's."""

    def __init__(self, params: Params, station: str) -> None:
        self._params, self._station = params, station
        self._names: tuple[tuple[str, str], ...] = ()  # (name, parameter) pairs of as_dict, for _n_declared
        self._n_declared = -1

    def __getattr__(self, name: str) -> Any:
        if name == "station_id":
            return self._station
        values = self._params.__dict__
        own = f"{self._station}.{name}"
        if own in values:
            return values[own]
        if name in values:
            return values[name]
        raise AttributeError(f"no parameter {own!r} or {name!r}")

    def as_dict(self) -> dict[str, Any]:
        """This station's parameter values by name (its own over the node's). The names are found once per set of
        declared parameters, not on every call: the node holds every station's, and the risk node asks per
        observation (a scan of all of them made the work per observation grow with the number of stations)."""
        values = self._params.__dict__
        if len(values) != self._n_declared:
            prefix = f"{self._station}."
            self._names = (*((k, k) for k in values if "." not in k),
                           *((k[len(prefix):], k) for k in values if k.startswith(prefix)))
            self._n_declared = len(values)
        return {**{name: values[key] for name, key in self._names}, "station_id": self._station}


class CorridorNode(WindsafeNode):
    """A WindsafeNode serving several stations: STATION_PARAMS are declared once per station in `stations`."""

    STATION_PARAMS: tuple[Param, ...] = ()
    EVENTS_EXECUTOR = True

    def _declare(self, params: tuple[Param, ...]) -> dict[str, Any]:
        override = self._parameter_overrides.get("stations")
        stations = list(override.value) if override is not None and override.value else []
        bad = [s for s in stations if not isinstance(s, str) or not _ROS_NAME.match(s)]
        if bad or len(set(stations)) != len(stations) or not stations:
            self.config_errors.append(f"parameter 'stations': need distinct ROS names, got {stations!r}")
            stations = [s for s in dict.fromkeys(stations) if s not in bad]
        self.stations = stations
        own = tuple(replace(p, name=f"{s}.{p.name}") for s in stations for p in self.STATION_PARAMS)
        self._specs.update({p.name: p for p in own})
        return super()._declare(params + own)

    def station_params(self, station: str) -> StationParams:
        return StationParams(self.p, station)


class StationView:
    """Base of a shared node's per-station object: `node`, `station`, `p` (the station's parameters) and the node's
    clock and logger, so that the single-station node's own methods run over this station's state.

    ``class StationRisk(StationView, source=RiskNode, borrow=("assessment", ...))`` takes those methods of the
    single-station node as they are (one code path for the per-station and the shared node)."""

    source: Any = None  # the single-station node class the methods are borrowed from

    def __init_subclass__(cls, source: type | None = None, borrow: tuple[str, ...] = (), **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.source = source
        for name in borrow:
            if name in cls.__dict__:
                raise TypeError(f"{cls.__name__}.{name} is both its own and borrowed from {source.__name__}")
            setattr(cls, name, inspect.getattr_static(source, name))

    def __init__(self, node: CorridorNode, station: str) -> None:
        self.node, self.station, self.p = node, station, node.station_params(station)

    def get_clock(self) -> Any:
        return self.node.get_clock()

    def get_logger(self) -> Any:
        return self.node.get_logger()

    def get_publishers_info_by_topic(self, topic: str) -> Any:
        return self.node.get_publishers_info_by_topic(topic)

    def count_publishers(self, topic: str) -> int:
        return self.node.count_publishers(topic)

    def diagnostics(self, hub: DiagnosticsHub, node_name: str) -> StationDiagnostics:
        """This station's status on the shared node's hub, named as the station's own `node_name` node names it."""
        return StationDiagnostics(hub, self.station, node_name, self.source.DIAGNOSTIC_TASK)


class StationDiagnostics(Diagnostics):
    """One station's status on a shared node; published by the node's DiagnosticsHub."""

    def __init__(self, hub: DiagnosticsHub, station: str, node_name: str, task: str) -> None:
        self._node, self._hub = _StationLog(hub.node.get_logger().get_child(station)), hub
        self.name = diagnostic_name(f"/{station}/{node_name}", task)
        self.hardware_id = station
        self.level, self.message = 0, "starting"
        self.values: dict[str, Any] = {}
        self.counters: Counter[str] = Counter()
        hub.members.append(self)

    def publish(self) -> None:
        self._hub.publish([self])


class _StationLog:
    """What Diagnostics.update needs of a node: a logger, here the station's child of the shared node's."""

    def __init__(self, logger: Any) -> None:
        self._logger = logger

    def get_logger(self) -> Any:
        return self._logger


class DiagnosticsHub:
    """One /diagnostics publisher for every station of a shared node: all statuses once a second, a change at once."""

    def __init__(self, node: WindsafeNode, period_s: float = 1.0) -> None:
        self.node = node
        self.members: list[StationDiagnostics] = []
        self._pub = node.diag._pub  # the node's own /diagnostics publisher
        node.create_timer(period_s, lambda: self.publish(self.members), clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self, members: list[StationDiagnostics]) -> None:
        if not members:
            return
        msg = DiagnosticArray(status=[m.status() for m in members])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self._pub.publish(msg)


def prefixed(station: str, exc: ConfigError) -> str:
    """A per-station check's message with the parameter named as the shared node declares it."""
    return re.sub(r"parameter '([^']+)'", lambda m: f"parameter '{station}.{m.group(1)}'", str(exc))
