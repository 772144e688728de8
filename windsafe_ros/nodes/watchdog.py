"""Publisher watchdog: more publishers than expected on a station's wind, risk or advisory topic is an intrusion.

A second instrument on the same topics, a stray test graph, or a host on the network publishing `/<station>/advisory`
all show in the ROS graph as extra publishers. A publisher from a node name not already publishing there counts at
once; a second endpoint of the same node name is what a restarted node looks like until the dead one's DDS lease
runs out, so it counts only after `grace_s`. A deliberate attacker can copy names: signatures (docs/security.md)
are the protection, the watchdog catches what is visible.
"""

from __future__ import annotations

from collections import Counter
from typing import Any


def intrusion(publishers: dict[str, list[str]], expected: dict[str, int], duplicate_since: dict[str, float],
              now_s: float, grace_s: float) -> str | None:
    """The intrusion message for these publisher node names per topic, or None; updates `duplicate_since`.

    `publishers` maps a topic to the fully qualified node name of each of its publishers; `expected` its allowed
    count (0 = not checked).
    """
    problems = []
    for topic, names in publishers.items():
        allowed = expected.get(topic, 0)
        if allowed <= 0 or len(names) <= allowed:
            duplicate_since.pop(topic, None)
            continue
        nodes = Counter(names)
        since = duplicate_since.setdefault(topic, now_s)
        if len(nodes) > allowed or now_s - since >= grace_s:
            listed = ", ".join(f"{n} x{c}" if c > 1 else n for n, c in sorted(nodes.items()))
            problems.append(f"{len(names)} publishers on {topic} (expected {allowed}: {listed})")
    return "; ".join(problems) or None


class PublisherWatchdog:
    """Checks a node's view of the graph for the topics in `expected` (relative names resolved by the node)."""

    def __init__(self, node: Any, expected: dict[str, int], grace_s: float) -> None:
        self.node = node
        self.expected = {node.resolve_topic_name(t): n for t, n in expected.items() if n > 0}
        self.grace_s = grace_s
        self._duplicate_since: dict[str, float] = {}

    def check(self, now_s: float) -> str | None:
        """The current intrusion message, or None."""
        publishers = {  # names only where the count is over (a count is ~5x cheaper than the endpoints' info)
            topic: [f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                    for i in self.node.get_publishers_info_by_topic(topic)]
            if self.node.count_publishers(topic) > allowed else []
            for topic, allowed in self.expected.items()
        }
        return intrusion(publishers, self.expected, self._duplicate_since, now_s, self.grace_s)
