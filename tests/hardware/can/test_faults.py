"""Fault injection on the virtual bus: both sides reach the safe state within 3 periods.

Timeline conventions (lockstep, one frame per period each way): command frame k is the
one the driver writes in period k, and the box applies it during k → k+1; status frame k
carries sample k, which the driver reads in period k (frame 0 is the box's initial status).
"""

from __future__ import annotations

import pytest

from hardware.base import FaultFlag
from hardware.can.codec import BoxFault
from hardware.can.inject import FaultPlan
from tests.hardware.can.lockstep import Period, make_pair, run

FIRST = 20  # the first faulty frame
N = FIRST + 15
V = 2.0


def _healthy_until(periods: list[Period], k_end: int) -> None:
    for p in periods[:k_end]:
        assert p.sample.faults == FaultFlag.NONE, p
        assert p.box_motor_on and p.box_applied_v == V, p


def _safe_from(periods: list[Period], driver_k: int, motor_off_k: int, flag: FaultFlag) -> None:
    """Driver reports ``flag`` (disabled) in every sample from ``driver_k`` on, and the
    box applies 0 V in every period from ``motor_off_k`` on."""
    for p in periods[driver_k:]:
        assert p.sample.faults & flag, p
        assert p.sample.faults & FaultFlag.DRIVER_DISABLED, p
        assert p.sample.applied_v == 0.0, p
    for p in periods[motor_off_k:]:
        assert not p.box_motor_on and p.box_applied_v == 0.0, p


def test_healthy_path_has_no_faults() -> None:
    driver = make_pair()
    periods = run(driver, 200, V)
    _healthy_until(periods, 200)
    assert driver.frames_rejected == 0 and driver.box.frames_rejected == 0
    driver.close()


@pytest.mark.parametrize("n_dropped", [1, 2])
def test_lost_commands_are_a_counter_jump_at_the_next_frame(n_dropped: int) -> None:
    driver = make_pair(FaultPlan(drop=set(range(FIRST, FIRST + n_dropped))))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST + n_dropped)  # the box holds the last command meanwhile
    off = FIRST + n_dropped  # the next frame's counter jumps by n_dropped + 1
    assert periods[off].box_safe
    _safe_from(periods, off + 1, off, FaultFlag.BUS_COUNTER)
    assert driver.box.box_fault is BoxFault.COUNTER
    driver.close()


@pytest.mark.parametrize("n_dropped", [1, 2])
def test_lost_status_frames_are_a_counter_jump_at_the_next_frame(n_dropped: int) -> None:
    driver = make_pair(status_plan=FaultPlan(drop=set(range(FIRST, FIRST + n_dropped))))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST)
    for p in periods[FIRST : FIRST + n_dropped]:  # no new status: the last one is repeated
        assert p.sample.faults == FaultFlag.NONE
        assert p.sample == periods[FIRST - 1].sample
    _safe_from(periods, FIRST + n_dropped, FIRST + n_dropped, FaultFlag.BUS_COUNTER)
    driver.close()


def test_three_lost_commands_switch_the_box_off_in_the_third_period() -> None:
    driver = make_pair(FaultPlan(drop={FIRST, FIRST + 1, FIRST + 2}))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST + 2)
    assert periods[FIRST + 2].box_safe  # box: 3rd period without a command → motor off
    assert periods[FIRST + 2].driver_latched  # driver: box's status said so at once
    _safe_from(periods, FIRST + 3, FIRST + 2, FaultFlag.BUS_TIMEOUT)
    assert driver.box.box_fault is BoxFault.TIMEOUT
    driver.close()


def test_three_lost_status_frames_latch_the_driver_in_the_third_period() -> None:
    driver = make_pair(status_plan=FaultPlan(drop={FIRST, FIRST + 1, FIRST + 2}))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST)
    # status frames FIRST..FIRST+2 missing: latched when the third one is due (at the
    # end of period FIRST+1's step), so the sample of period FIRST+2 says so and the
    # command of period FIRST+2 switches the motor off
    assert not periods[FIRST].driver_latched
    assert periods[FIRST + 1].driver_latched
    _safe_from(periods, FIRST + 2, FIRST + 2, FaultFlag.BUS_TIMEOUT)
    assert not driver.box.safe  # the box is off because the driver says so, not a fault
    driver.close()


def test_bad_command_crc_switches_the_box_off_at_once() -> None:
    driver = make_pair(FaultPlan(corrupt={FIRST}))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST)
    assert periods[FIRST].box_safe and not periods[FIRST].box_motor_on
    _safe_from(periods, FIRST + 1, FIRST, FaultFlag.BUS_CRC)
    assert driver.box.box_fault is BoxFault.CRC
    driver.close()


def test_bad_status_crc_latches_the_driver_at_once() -> None:
    driver = make_pair(status_plan=FaultPlan(corrupt={FIRST}))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST)
    _safe_from(periods, FIRST, FIRST, FaultFlag.BUS_CRC)
    driver.close()


def test_command_counter_jump_switches_the_box_off_at_once() -> None:
    driver = make_pair(FaultPlan(counter_jump={FIRST: 1}))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST)
    _safe_from(periods, FIRST + 1, FIRST, FaultFlag.BUS_COUNTER)
    assert driver.box.box_fault is BoxFault.COUNTER
    driver.close()


def test_status_counter_jump_latches_the_driver_at_once() -> None:
    driver = make_pair(status_plan=FaultPlan(counter_jump={FIRST: 3}))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST)
    _safe_from(periods, FIRST, FIRST, FaultFlag.BUS_COUNTER)
    driver.close()


def test_a_reordered_late_command_is_a_counter_fault() -> None:
    driver = make_pair(FaultPlan(delay={FIRST: 1}))  # frame FIRST arrives after FIRST+1
    periods = run(driver, N, V)
    # period FIRST: nothing arrives (held last command); FIRST+1: counter jumps by 2
    _healthy_until(periods, FIRST + 1)
    _safe_from(periods, FIRST + 2, FIRST + 1, FaultFlag.BUS_COUNTER)
    driver.close()


def test_commands_late_by_one_period_are_tolerated() -> None:
    driver = make_pair(FaultPlan(delay_from=(FIRST, 1)))
    periods = run(driver, N, V)
    _healthy_until(periods, N)
    driver.close()


def test_commands_late_by_two_periods_switch_the_box_off() -> None:
    driver = make_pair(FaultPlan(delay_from=(FIRST, 2)))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST + 2)
    assert periods[FIRST + 2].box_safe  # the first late frame is 2 periods old
    _safe_from(periods, FIRST + 3, FIRST + 2, FaultFlag.BUS_TIMEOUT)
    driver.close()


def test_status_late_by_two_periods_latches_the_driver() -> None:
    driver = make_pair(status_plan=FaultPlan(delay_from=(FIRST, 2)))
    periods = run(driver, N, V)
    _healthy_until(periods, FIRST)
    # status frame FIRST arrives in period FIRST+2, two periods old
    assert not periods[FIRST].driver_latched
    assert periods[FIRST + 1].driver_latched
    _safe_from(periods, FIRST + 2, FIRST + 2, FaultFlag.BUS_TIMEOUT)
    driver.close()


def test_stopped_command_sender_switches_the_box_off_and_it_stays_off() -> None:
    driver = make_pair(FaultPlan(stop_after=FIRST))
    periods = run(driver, N + 50, V)
    _healthy_until(periods, FIRST + 2)
    assert periods[FIRST + 2].box_safe
    _safe_from(periods, FIRST + 3, FIRST + 2, FaultFlag.BUS_TIMEOUT)
    driver.close()


def test_stopped_box_latches_the_driver_and_it_stays_latched() -> None:
    driver = make_pair(status_plan=FaultPlan(stop_after=FIRST))
    periods = run(driver, N + 50, V)
    assert periods[FIRST + 1].driver_latched and not periods[FIRST].driver_latched
    _safe_from(periods, FIRST + 2, FIRST + 2, FaultFlag.BUS_TIMEOUT)
    driver.close()


def test_plate_returns_to_limp_home_after_a_bus_fault() -> None:
    driver = make_pair(FaultPlan(corrupt={200}))
    periods = run(driver, 800, 1.6)
    opened = periods[199].sample.sensor1_deg
    assert opened > 25.0  # 1.6 V opens the plate well past limp-home (17.5°)
    final = periods[-1].sample.sensor1_deg
    assert abs(final - driver.unit.limp_home_deg) < 1.0  # springs return it
    driver.close()


def test_reset_fault_recovers_both_sides() -> None:
    driver = make_pair(FaultPlan(corrupt={FIRST}))
    run(driver, N, V)
    assert driver.fault_latched and driver.box.safe
    driver.reset_fault()
    periods = run(driver, 20, V)
    assert all(not p.driver_latched for p in periods)
    assert not driver.box.safe
    # the reset frame clears the box; from then on the motor follows the commands
    assert all(p.box_motor_on and p.box_applied_v == V for p in periods)
    assert all(p.sample.faults == FaultFlag.NONE for p in periods[1:])
    driver.close()


def test_reset_while_the_fault_persists_latches_again() -> None:
    driver = make_pair(FaultPlan(stop_after=FIRST))
    run(driver, N, V)
    driver.reset_fault()
    periods = run(driver, 10, V)
    assert periods[-1].driver_latched and driver.box.safe
    assert all(not p.box_motor_on for p in periods)
    driver.close()
