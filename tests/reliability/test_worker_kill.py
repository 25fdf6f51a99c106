"""A killed worker: SIGKILL a connected unit's runtime worker in a live app (realtime)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.reliability.worker_kill import kill_in_app

pytestmark = pytest.mark.slow


def test_killed_worker_is_reported_safe_and_reconnects(tmp_path: Path) -> None:
    out = kill_in_app(tmp_path)
    # reported: dead with SIGKILL's exit code, within a second, in status and metrics
    assert out.reported_after_ms is not None and out.reported_after_ms < 1000, out
    assert out.crash is not None and "-9" in out.crash, out
    assert out.metrics_alive == 0.0, out
    # safe: nothing can drive the unit (a dead worker's plant is gone; motor commands 409)
    assert out.refused_status == 409, out
    # the API stayed up, and a reconnect starts a fresh worker with the motor off
    assert out.healthz_during == 200 and out.http_5xx == 0, out
    assert out.reconnect_status == 200 and out.new_pid not in (None, out.old_pid), out
    assert out.reconnected_mode == "off" and out.reconnected_faults == [], out
    # the telemetry continues (sequence numbers keep increasing) and commands work
    assert out.seq_after > out.seq_before, out
    assert out.voltage_after_status == 200, out
    assert out.ok
