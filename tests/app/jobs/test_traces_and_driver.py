"""Trace files and the job driver wrapper, against known signals and the simulator."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from app.jobs.base import JobCancelled, JobContext, UnitInfo
from app.jobs.driving import JobDriver
from app.traces import Trace, TraceError, read_mdf4, to_csv, unit_of, write_mdf4


def test_mdf4_round_trip_keeps_samples_and_units(tmp_path):
    t = np.arange(500) * 1e-3
    trace = Trace(
        t_s=t,
        channels={
            "sensor1_deg": np.sin(2 * np.pi * 5 * t) * 10 + 20,
            "applied_v": np.where(t > 0.2, 1.5, -0.25),
            "region": (t > 0.25).astype(np.int32),
        },
    )
    back = read_mdf4(write_mdf4(tmp_path / "a.mf4", trace))
    np.testing.assert_array_equal(back.t_s, t)
    assert list(back.channels) == ["sensor1_deg", "applied_v", "region"]
    for name, values in trace.channels.items():
        np.testing.assert_array_equal(back.channels[name], values)
    from asammdf import MDF

    with MDF(tmp_path / "a.mf4") as mdf:
        assert mdf.get("sensor1_deg").unit == "deg"
        assert mdf.get("applied_v").unit == "V"
    lines = to_csv(back).splitlines()
    assert lines[0] == "t_s,sensor1_deg,applied_v,region" and len(lines) == 501
    assert [float(x) for x in lines[300].split(",")[:3]] == [
        t[299],
        back.channels["sensor1_deg"][299],
        1.5,
    ]


def test_units_from_names_and_bad_traces():
    assert (unit_of("b_u_v"), unit_of("current_a"), unit_of("t_s"), unit_of("mode")) == (
        "V", "A", "s", "",
    )  # fmt: skip
    with pytest.raises(TraceError, match="sensor1_deg"):
        Trace(t_s=np.arange(3.0), channels={"sensor1_deg": np.zeros(4)})
    with pytest.raises(TraceError, match="increase"):
        Trace(t_s=np.array([0.0, 0.0, 1.0]))


def _job(event: threading.Event, seen: list[float]) -> JobContext:
    unit = UnitInfo(1, "X", "simulated", {"address": "nominal"})
    return JobContext(1, unit, app=None, cancel_event=event, on_progress=seen.append,  # type: ignore[arg-type]
                      min_interval_s=0.0)  # fmt: skip


def test_job_driver_records_the_plant_and_stops_on_cancel():
    from hardware.simulated import SimulatedThrottle

    sim = SimulatedThrottle("nominal", seed=3)
    sim.enable()
    event, seen = threading.Event(), list[float]()
    driver = JobDriver(sim, _job(event, seen), expected_samples=2000, check_every=100)
    for _ in range(1000):  # 1 s at +3 V: the plate opens well above limp-home
        driver.read()
        driver.write(3.0)
        driver.step()
    trace = driver.trace()
    assert trace is not None and trace.n_samples == 1000
    np.testing.assert_allclose(np.diff(trace.t_s), 1e-3)
    assert trace.channels["sensor1_deg"][0] < 18.5 < 40 < trace.channels["sensor1_deg"][-1]
    assert np.all(trace.channels["applied_v"] == 3.0)
    assert seen and seen[-1] == pytest.approx(50.0)
    event.set()
    with pytest.raises(JobCancelled):
        for _ in range(100):
            driver.read()
            driver.write(0.0)
            driver.step()
    assert driver.samples == 1100
