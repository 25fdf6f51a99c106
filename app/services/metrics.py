"""Prometheus text exposition (format 0.0.4) of the server's counters and gauges.

A small registry instead of a dependency: HTTP requests by method, route template and
status, their total duration, failed and rate-limited logins, and gauges the caller
supplies at scrape time (units, parameter sets and runs by status; runtime health once
units are connected).
"""

from __future__ import annotations

import threading
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field

Labels = tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Gauge:
    """One gauge family for a scrape: name, help text and (labels, value) samples."""

    name: str
    help: str
    samples: tuple[tuple[Labels, float], ...]
    kind: str = "gauge"


def _escape(value: str) -> str:
    return value.replace("\\", "\\\\").replace("\n", "\\n").replace('"', '\\"')


def _labels(labels: Labels) -> str:
    if not labels:
        return ""
    return "{" + ",".join(f'{key}="{_escape(val)}"' for key, val in labels) + "}"


def _number(value: float) -> str:
    if value != value:  # NaN
        return "NaN"
    if value in (float("inf"), float("-inf")):
        return "+Inf" if value > 0 else "-Inf"
    return repr(float(value)) if not float(value).is_integer() else str(int(value))


@dataclass
class Metrics:
    """The process's counters; ``render(extra)`` gives the exposition text."""

    _lock: threading.Lock = field(default_factory=threading.Lock)
    _requests: dict[Labels, int] = field(default_factory=lambda: defaultdict(int))
    _duration_s: dict[Labels, float] = field(default_factory=lambda: defaultdict(float))
    _logins: dict[Labels, int] = field(default_factory=lambda: defaultdict(int))

    def observe_request(self, method: str, route: str, status: int, duration_s: float) -> None:
        """Count one finished HTTP request."""
        key = (("method", method), ("route", route), ("status", str(status)))
        with self._lock:
            self._requests[key] += 1
            self._duration_s[key[:2]] += duration_s

    def observe_login(self, outcome: str) -> None:
        """Count one login attempt: ``ok``, ``failed`` or ``limited``."""
        with self._lock:
            self._logins[(("outcome", outcome),)] += 1

    def families(self) -> list[Gauge]:
        """The counters as metric families (a consistent snapshot)."""
        with self._lock:
            requests = tuple(sorted(self._requests.items()))
            duration = tuple(sorted(self._duration_s.items()))
            logins = tuple(sorted(self._logins.items()))
        return [
            Gauge(
                "throttlelab_http_requests_total",
                "HTTP requests by method, route template and status code.",
                tuple((k, float(v)) for k, v in requests),
                "counter",
            ),
            Gauge(
                "throttlelab_http_request_duration_seconds_total",
                "Time spent answering HTTP requests, by method and route template.",
                duration,
                "counter",
            ),
            Gauge(
                "throttlelab_logins_total",
                "Login attempts by outcome (ok, failed, limited).",
                tuple((k, float(v)) for k, v in logins),
                "counter",
            ),
        ]

    def render(self, extra: Iterable[Gauge] = ()) -> str:
        """The exposition text of the counters followed by ``extra`` families."""
        lines: list[str] = []
        for family in [*self.families(), *extra]:
            lines.append(f"# HELP {family.name} {family.help}")
            lines.append(f"# TYPE {family.name} {family.kind}")
            for labels, value in family.samples:
                lines.append(f"{family.name}{_labels(labels)} {_number(value)}")
        return "\n".join(lines) + "\n"
