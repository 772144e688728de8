"""Advisory policy settings: targets, safety factor, hysteresis, hold time and fail-safe fallback (docs/advisory.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fnmatch import fnmatchcase

import numpy as np

from windsafe_ros.errors import ConfigError

#: Default vulnerable classes (fnmatch patterns): the classes that get the fail-safe fallback when data are unknown.
DEFAULT_VULNERABLE = ("high_sided_*", "articulated_*", "*van*", "bus*", "coach*", "motorhome*", "*caravan*",
                      "*trailer*", "motorcycle*")
#: Default per-class accident-index targets ("pattern:beta"); the rest use `beta_target`.
DEFAULT_BETA_BY_CLASS = ("high_sided_*:3.8", "articulated_*:3.8", "bus*:3.8", "coach*:3.8")


@dataclass(frozen=True)
class AdvisoryConfig:
    """Every setting of the advisory policy; names and meanings equal the advisory node's ROS parameters."""

    beta_target: float = 3.1  # accident index every mode must keep (ISO 2394 / EN 1990 range 3.1-3.8)
    beta_target_by_class: tuple[str, ...] = DEFAULT_BETA_BY_CLASS  # "pattern:beta", first match wins
    gust_safety_factor: float = 1.4  # gust must stay below U_crit / factor (TxDOT 30 % reduction ~ 2:1 moment)
    beta_hysteresis: float = 0.3  # extra beta needed before a speed is relaxed to
    gust_hysteresis: float = 0.1  # relax only when gust * factor * (1 + this) < U_crit
    relax_hold_s: float = 600.0  # relaxing conditions must hold this long (message stamps)
    advisory_min_fraction: float = 0.6  # max speed >= fraction x ladder top -> advisory, below -> restricted
    vulnerable_classes: tuple[str, ...] = DEFAULT_VULNERABLE  # fnmatch patterns
    fallback_speed_kmh: float = 40.0  # vulnerable classes' max speed when data are unknown; 0 = closed
    risk_timeout_s: float = 10.0  # no RiskAssessment for this long (node clock) -> unknown; also max stamp gap
    valid_for_s: float = 60.0  # valid_until = data stamp + this
    targets: dict[str, float] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Reject values that would make the policy meaningless, with the parameter's name."""
        checks = {
            "beta_target": (-8.0, 8.0), "gust_safety_factor": (1.0, 10.0), "beta_hysteresis": (0.0, 8.0),
            "gust_hysteresis": (0.0, 1.0), "relax_hold_s": (0.0, 86400.0), "advisory_min_fraction": (0.0, 1.0),
            "fallback_speed_kmh": (0.0, 300.0), "risk_timeout_s": (0.01, 86400.0), "valid_for_s": (0.0, 86400.0),
        }
        for name, (lo, hi) in checks.items():
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or not lo <= value <= hi:
                raise ConfigError(f"parameter '{name}': {value!r} is outside [{lo}, {hi}]")
        for entry in self.beta_target_by_class:
            parse_class_target(entry)

    def beta_targets(self, classes: Sequence[str]) -> np.ndarray:
        """Target beta per class (n_class,): the first matching `beta_target_by_class` pattern, else beta_target."""
        pairs = [parse_class_target(e) for e in self.beta_target_by_class]
        out = np.full(len(classes), float(self.beta_target))
        for i, name in enumerate(classes):
            for pattern, beta in pairs:
                if fnmatchcase(name, pattern):
                    out[i] = beta
                    break
        return out

    def vulnerable(self, classes: Sequence[str]) -> np.ndarray:
        """Bool per class: does the fail-safe fallback apply to it (any `vulnerable_classes` pattern matches)."""
        return np.array([any(fnmatchcase(c, p) for p in self.vulnerable_classes) for c in classes], dtype=bool)


def parse_class_target(entry: str) -> tuple[str, float]:
    """'pattern:beta' -> (pattern, beta); ConfigError naming `beta_target_by_class` otherwise."""
    pattern, sep, value = str(entry).rpartition(":")
    try:
        beta = float(value)
    except ValueError:
        beta = math.nan
    if not sep or not pattern or not math.isfinite(beta) or not -8.0 <= beta <= 8.0:
        raise ConfigError(f"parameter 'beta_target_by_class': {entry!r} is not 'class_pattern:beta' (|beta| <= 8)")
    return pattern, beta
