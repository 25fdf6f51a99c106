"""Lockstep runtime in a spawned worker: equivalence with the driver, modes, faults."""

from __future__ import annotations

import time

import numpy as np
import pytest

from app.runtime import (
    RECORD_DTYPE,
    DriverSpec,
    LawSpec,
    Mode,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
    RuntimeStartError,
    UnitRuntime,
)
from core.identification.signals import ramp, steps
from hardware.base import FaultFlag
from hardware.simulated import SimulatedThrottle

from .conftest import lockstep_config


def _direct(voltages_v: list[tuple[float, int]], seed: int) -> list:
    """The same open-loop run straight on the driver: read, write, step per sample."""
    drv = SimulatedThrottle("nominal", seed=seed)
    samples = []
    for v, n in voltages_v:
        for _ in range(n):
            s = drv.read()
            applied = drv.write(v)
            drv.step()
            samples.append((s, applied))
    return samples


def test_open_loop_voltage_matches_the_driver_run_directly(runtime: UnitRuntime) -> None:
    plan = [(1.5, 300), (3.0, 400), (-2.0, 300), (13.0, 50)]  # 13 V: refused
    runtime.set_mode("voltage")
    for v, n in plan:
        if abs(v) <= 12.0:
            runtime.set_voltage(v)
            runtime.run_ticks(n)
    with pytest.raises(RuntimeCommandError, match=r"voltage_v=13\.0"):
        runtime.set_voltage(13.0)
    recs, nxt, gaps = runtime.reader().read_since(0)
    expected = _direct(plan[:3], seed=3)
    assert gaps == 0 and nxt == len(expected) == recs.size
    assert np.array_equal(recs["seq"], np.arange(recs.size))
    assert np.array_equal(recs["t_s"], [s.t_s for s, _ in expected])
    assert np.array_equal(recs["sensor1_deg"], [s.sensor1_deg for s, _ in expected])
    assert np.array_equal(recs["sensor2_deg"], [s.sensor2_deg for s, _ in expected])
    assert np.array_equal(recs["current_a"], [s.current_a for s, _ in expected])
    assert np.array_equal(recs["applied_v"], [a for _, a in expected])
    assert np.all(recs["mode"] == Mode.VOLTAGE)
    # physics: 3 V opens the plate well past limp-home (≈ 100 °/V above b_u); -2 V
    # closes it below limp-home with the much smaller gain below b_l (≈ 15 °/V)
    assert recs["sensor1_deg"][699] > 40.0
    assert 2.0 < recs["sensor1_deg"][-1] < 12.5


def test_closed_loop_tracks_the_reference(runtime: UnitRuntime) -> None:
    runtime.set_reference(30.0)
    runtime.set_mode("closed_loop")
    runtime.run_ticks(2500)
    runtime.set_reference(45.0)
    runtime.run_ticks(2500)
    recs, _, _ = runtime.reader().read_since(0)
    for ref, window in ((30.0, recs[2000:2500]), (45.0, recs[4500:5000])):
        theta = window["sensor1_deg"]
        assert np.all(window["reference_deg"] == ref)
        # a P law (0.05 V/°) leaves a steady-state error of a few degrees (0.1 V of
        # missing spring torque is 2°): below the reference, close to it, no oscillation
        assert 0.0 < ref - theta.mean() < 3.0, theta.mean()
        assert theta.std() < 0.2
    assert np.all(recs["mode"] == Mode.CLOSED_LOOP)
    # the law's telemetry is recorded: compensated = u + 0.25, estimates, region
    np.testing.assert_allclose(recs["compensated_v"], recs["voltage_v"] + 0.25)
    assert np.all(recs["b_u_v"] == 1.1) and np.all(recs["dzpos_deg"] == 17.5)
    assert set(np.unique(recs["region"][2000:])) == {1}


def test_voltage_experiment_returns_exactly_n_samples(runtime: UnitRuntime) -> None:
    runtime.set_voltage(0.5)
    runtime.set_mode("voltage")
    runtime.run_ticks(10)
    signal = ramp(0.0, 3.0, 1.2)
    handle = runtime.start_experiment(signal, target="voltage")
    assert handle.n_samples == 1200
    runtime.run_ticks(1500)
    rec = handle.result(10)
    assert rec.completed and rec.error is None
    assert rec.records.dtype == RECORD_DTYPE and rec.records.size == 1200
    assert np.array_equal(rec.records["voltage_v"], signal.array())
    assert np.all(rec.records["mode"] == Mode.EXPERIMENT)
    ring, _, _ = runtime.reader().read_since(0)
    assert ring[10:1210].tobytes() == rec.records.tobytes()  # the same ticks as the ring
    assert np.all(ring["mode"][1210:] == Mode.VOLTAGE)  # back to what it was
    assert np.all(ring["voltage_v"][1210:] == 0.5)


def test_reference_experiment_drives_the_law(runtime: UnitRuntime) -> None:
    signal = steps([25.0, 35.0], 0.6)
    handle = runtime.start_experiment(signal, target="reference")
    runtime.run_ticks(1300)
    rec = handle.result(10)
    assert rec.completed and rec.records.size == signal.n_samples == 1200
    assert np.array_equal(rec.records["reference_deg"], signal.array())
    assert 0.0 < 35.0 - rec.records["sensor1_deg"][-100:].mean() < 3.0  # P-law error
    assert runtime.status()["mode"] == "off"  # it started from off
    ring, _, _ = runtime.reader().read_since(0)
    assert np.all(ring["driver_faults"][1201:] & FaultFlag.DRIVER_DISABLED)


def test_exception_in_the_law_turns_the_motor_off_and_latches() -> None:
    law = LawSpec("tests.app.runtime.laws:ExplodingLaw", {"after": 50, "kp_v_per_deg": 0.05})
    events: list[tuple[str, object]] = []
    rt = UnitRuntime(lockstep_config(law=law), on_event=lambda k, p: events.append((k, p)))
    rt.start()
    try:
        rt.set_reference(40.0)
        rt.set_mode("closed_loop")
        handle_ticks = rt.run_ticks(200)
        assert handle_ticks["tick"] == 200
        st = rt.status()
        assert st["mode"] == "off" and st["faults"] == RuntimeFault.EXCEPTION
        assert "ZeroDivisionError" in st["fault_message"] and not st["driver_enabled"]
        assert abs(st["fault_wall_time_s"] - time.time()) < 60  # when it latched, for the banner
        recs, _, _ = rt.reader().read_since(0)
        assert np.all(recs["mode"][:50] == Mode.CLOSED_LOOP)
        assert np.all(recs["mode"][50:] == Mode.OFF) and np.all(recs["applied_v"][50:] == 0.0)
        assert np.all(recs["runtime_faults"][50:] == RuntimeFault.EXCEPTION)
        assert np.all(recs["driver_faults"][51:] & FaultFlag.DRIVER_DISABLED)
        # the springs return the plate towards limp-home with the motor off
        rt.run_ticks(1500)
        recs, _, _ = rt.reader().read_since(0)
        assert abs(recs["sensor1_deg"][-1] - 17.5) < 1.0
        with pytest.raises(RuntimeCommandError, match="reset_fault"):
            rt.set_mode("voltage")
        assert rt.health().faults == RuntimeFault.EXCEPTION and rt.faulted
        rt.reset_fault()
        assert rt.status()["fault_wall_time_s"] is None
        rt.set_mode("voltage")
        assert rt.health().faults == RuntimeFault.NONE
        assert any(kind == "fault" for kind, _ in events)
    finally:
        rt.close()


def test_driver_fault_latches_after_the_debounce(runtime: UnitRuntime) -> None:
    runtime.set_voltage(1.5)
    runtime.set_mode("voltage")
    runtime.run_ticks(20)
    runtime.request("inject", method="inject_sensor_fault", args=[1, "open"])
    runtime.run_ticks(20)
    recs, _, _ = runtime.reader().read_since(0)
    flagged = np.nonzero(recs["driver_faults"] & FaultFlag.SENSOR1_OUT_OF_RANGE)[0]
    first = int(flagged[0])
    assert first == 20
    latched = np.nonzero(recs["runtime_faults"] & RuntimeFault.DRIVER_FAULT)[0]
    assert int(latched[0]) == first + 4  # 5 ms debounce: the 5th faulty sample latches
    assert np.all(recs["mode"][first + 4 :] == Mode.OFF)
    assert np.all(recs["applied_v"][first + 4 :] == 0.0)


def test_bad_commands_are_refused_with_the_value(runtime: UnitRuntime) -> None:
    with pytest.raises(RuntimeCommandError, match="mode must be one of"):
        runtime.set_mode("turbo")
    with pytest.raises(RuntimeCommandError, match="reference_deg=95"):
        runtime.set_reference(95.0)
    with pytest.raises(RuntimeCommandError, match="decimation must be >= 1"):
        runtime.set_decimation(0)
    with pytest.raises(RuntimeCommandError, match="unknown command"):
        runtime.request("launch")
    with pytest.raises(RuntimeCommandError, match="n_samples"):
        runtime.start_experiment(object())
    with pytest.raises(RuntimeCommandError, match="method must be one of"):
        runtime.request("inject", method="__init__")
    runtime.run_ticks(5)  # the loop is still fine
    assert runtime.status()["tick"] == 5


def test_decimation_publishes_every_nth_tick(runtime: UnitRuntime) -> None:
    runtime.set_decimation(10)
    runtime.run_ticks(100)
    recs, nxt, gaps = runtime.reader().read_since(0)
    assert nxt == 10 and gaps == 0
    assert np.array_equal(recs["seq"], np.arange(10))
    assert np.array_equal(recs["tick"], np.arange(9, 100, 10))


def test_start_up_error_names_the_driver() -> None:
    cfg = RuntimeConfig(driver=DriverSpec("no-such-driver"), pacing="lockstep")
    rt = UnitRuntime(cfg)
    try:
        with pytest.raises(RuntimeStartError, match="no-such-driver"):
            rt.start()
        assert not rt.is_alive()
    finally:
        rt.close()


def test_a_law_that_measures_the_current_gets_the_samples_current() -> None:
    law = LawSpec("tests.app.runtime.laws:make_current_law", {"kp_v_per_deg": 0.05, "bias_v": 1.1})
    rt = UnitRuntime(lockstep_config(law=law), name="current")
    rt.start()
    try:
        rt.set_reference(30.0)
        rt.set_mode("closed_loop")
        rt.run_ticks(300)
        recs, _, _ = rt.reader().read_since(0)
    finally:
        rt.close()
    closed = recs[recs["mode"] == Mode.CLOSED_LOOP]
    assert closed.size > 250
    # the law saw each sample's own current (the P law's drive makes it nonzero)
    np.testing.assert_array_equal(closed["compensated_v"], closed["current_a"])
    assert np.all(np.abs(closed["current_a"][50:]) > 0.05)


def test_an_experiment_a_fault_ends_before_its_ack_is_read_still_hands_back_its_record(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    law = LawSpec("tests.app.runtime.laws:ExplodingLaw", {"after": 0, "kp_v_per_deg": 0.05})
    rt = UnitRuntime(lockstep_config(law=law))
    rt.start()
    try:
        send = rt.send

        def send_then_let_the_fault_end_it(name: str, **args: object):  # type: ignore[no-untyped-def]
            fut = send(name, **args)
            if name == "start_experiment":
                fut.result(10)  # acked; the caller has not read it yet
                rt.run_ticks(5)  # the law raises at once: the fault ends the experiment
                fut.experiment.result(10)  # the reader thread has finished it
            return fut

        monkeypatch.setattr(rt, "send", send_then_let_the_fault_end_it)
        handle = rt.start_experiment(steps([25.0, 35.0], 0.6), target="reference")
        rec = handle.result(10)
        assert not rec.completed and "ZeroDivisionError" in str(rec.error)
    finally:
        rt.close()
