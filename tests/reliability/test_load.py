"""Load: 60 s of realtime pacing, 20 WebSocket clients and REST load on a live server."""

from __future__ import annotations

import pytest

from tests.reliability.load import run_load

pytestmark = pytest.mark.slow

DURATION_S = 60.0


def test_load_no_gaps_no_5xx() -> None:
    out = run_load(DURATION_S, n_ws=20)
    print(out.lines())  # the loop-health figures (pytest -s, or the report on failure)
    assert out.generator_line, "the load generator did not report"
    assert out.rest_requests > 100 and out.ws_batches > 20 * 10, out.lines()
    assert out.rest_not_200 == 0 and out.http_5xx == 0, out.lines()
    # the recording client saw every sample of the interval, in order
    assert out.sequence_gaps == 0, (out.gap_events[:10], out.lines())
    assert out.recorded_samples > 0.9 * DURATION_S * 1000, out.lines()
    assert out.ticks >= out.recorded_samples * 0.9, out.lines()
