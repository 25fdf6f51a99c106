"""Impulsive positioning of a plate static friction holds below the dead-zone
(core.control.trajectory.position_tick), against the simulator's stick-slip physics."""

import dataclasses

import pytest

from core.control import DeadZone
from core.control.factory import make_law
from core.control.inverse import InverseModel
from core.control.law import ControlLaw, LawConfig
from core.control.trajectory import knock_amplitude
from core.control.trajectory_config import TrajectoryConfig
from core.plant import nominal_unit
from hardware.simulated import SimulatedThrottle

STATIC_PER_KINETIC = TrajectoryConfig.static_per_kinetic


def _run(law, drv, reference, n):
    positioned = False
    for _ in range(n):
        v = law.update(drv.read().sensor1_deg, reference)
        drv.write(v)
        drv.step()
        positioned |= law.positioning
    return positioned


def _without_knocks(law):
    cfg = dataclasses.replace(law.config, knock_band_deg=0.0)
    return ControlLaw(law.above, law.below, law.dead_zone, cfg, inverse=law.inverse)


TARGETS = (10.0, 11.5, 8.0, 14.0, 5.0, 16.0, 12.0, 9.0)


def _final_errors(law, seed):
    drv = SimulatedThrottle(nominal_unit(), seed=seed)
    law.reset(drv.read().sensor1_deg)
    errors, positioned = [], []
    for target in TARGETS:
        positioned.append(_run(law, drv, target, 400))
        errors.append(abs(drv.true_angle_deg - target))
    return errors, positioned


@pytest.mark.parametrize("seed", [0, 1])
def test_knocks_put_a_stuck_plate_on_target_where_the_loop_leaves_it_off(seed):
    unit = nominal_unit()
    law = make_law("tuned", unit, DeadZone(unit.b_u_v, unit.b_l_v, unit.limp_home_deg))
    errors, positioned = _final_errors(law, seed)
    # every ending below the dead-zone is positioned, and lands within 0.04°: SPEC §2's
    # settling band of 0.1 %angle = 0.09° less the sensor's 0.05° noise amplitude (the
    # law leaves a plate 0.035° short of the target, past it 0.02°)
    assert all(positioned)
    assert max(errors) < 0.04, errors
    # the same law without knocks: the loop's breakaway jumps leave plates further off
    plain, _ = _final_errors(_without_knocks(law), seed)
    assert max(plain) > max(errors), (plain, errors)


def test_the_knock_amplitude_learns_a_units_larger_static_friction():
    nominal = nominal_unit()
    sticky = nominal.with_changes(
        static_friction_below_nm=1.5 * nominal.static_friction_below_nm,
        kinetic_friction_below_nm=1.5 * nominal.kinetic_friction_below_nm,
    )
    dz = DeadZone(nominal.b_u_v, nominal.b_l_v, nominal.limp_home_deg)
    law = make_law("tuned", nominal, dz)  # the law's model has the nominal friction
    cfg = law.config
    first = knock_amplitude(
        cfg.knock_width,
        cfg.h_s,
        InverseModel.from_unit(nominal).pack().p,
        cfg.knock_gain,
        STATIC_PER_KINETIC,
    )
    drv = SimulatedThrottle(sticky, seed=3)
    law.reset(drv.read().sensor1_deg)
    errors = []
    for target in TARGETS:
        _run(law, drv, target, 500)
        errors.append(abs(drv.true_angle_deg - target))
    # the first knock (1.3 times the nominal threshold) is below this plate's threshold
    # (1.5 times it): the amplitude must have grown past 1.5 / 1.3 of the first to move it
    assert law.knock_amplitude_v > 1.5 / 1.3 * first
    assert max(errors[2:]) < 0.04, errors


def test_the_first_knock_just_exceeds_the_static_friction_from_the_bands_centre():
    """A plate held at the friction-free holding voltage (the middle of its friction
    band) breaks away under a knock of the computed threshold amplitude times 1.3, and
    not under 0.8 times it (the simulator's static friction 0.31 V below)."""
    unit = nominal_unit()
    inv = InverseModel.from_unit(unit)
    model = inv.pack()
    from core.control.feedforward import spring_voltage

    moved = {}
    for gain in (0.8, 1.3):
        drv = SimulatedThrottle(unit, seed=0, noise=False, start_deg=12.0)
        base = 0.0
        for _ in range(300):  # let it come to rest, then hold it at its band's centre
            base = spring_voltage(
                drv.true_angle_deg - unit.limp_home_deg, unit.b_u_v, unit.b_l_v, model
            )[0]
            drv.write(base)
            drv.step()
        assert drv.stuck
        start = drv.true_angle_deg
        amp = knock_amplitude(2, 1e-3, model.p, gain, STATIC_PER_KINETIC)
        for v in (amp, amp, -amp, -amp) + (0.0,) * 30:
            drv.write(base + v)
            drv.step()
        moved[gain] = drv.true_angle_deg - start
    assert moved[0.8] == 0.0
    assert 0.0 < moved[1.3] < 0.1


def test_positioning_settings_are_checked():
    with pytest.raises(ValueError, match="knock_band_deg"):
        LawConfig(knock_band_deg=-0.1)
    with pytest.raises(ValueError, match="knock_width"):
        LawConfig(knock_width=0)
    with pytest.raises(ValueError, match="hold_window"):
        LawConfig(knock_band_deg=0.02, hold_window=8)
    with pytest.raises(ValueError, match="knock_gain"):
        LawConfig(knock_gain=0.0)


def test_positioning_holds_the_armature_current_when_it_takes_over_from_a_pumped_loop():
    """The loop's voltage may spike just as positioning takes over (a −10 V spike broke
    spread:0:49 away at 8°, −40 °C). At the holding voltage the excess current decays
    with L/R (37 ms at −40 °C) and drives the plate on; the current-measuring law holds
    the current itself."""
    from core.plant import draw_unit
    from core.plant.dynamics import X_I

    unit, temp = draw_unit(0, 49), -40.0
    scale = unit.resistance_at(temp) / unit.resistance_ohm
    dz = DeadZone(unit.b_u_v * scale, unit.b_l_v * scale, unit.limp_home_deg)

    def drift_after_kick(law):
        drv = SimulatedThrottle(unit, seed=3, temperature_c=temp, start_deg=5.0)
        law.reset(drv.read().sensor1_deg)
        for _ in range(600):
            s = drv.read()
            drv.write(law.update(s.sensor1_deg, 5.0, s.current_a))
            drv.step()
        for _ in range(400):
            s = drv.read()
            drv.write(law.update(s.sensor1_deg, 8.0, s.current_a))
            drv.step()
            if law.positioning:
                break
        assert law.positioning
        start = drv.true_angle_deg
        drv._x[X_I] -= 0.3  # what the spike left in the armature: 0.3 A pulling down
        worst = 0.0
        for _ in range(60):
            s = drv.read()
            drv.write(law.update(s.sensor1_deg, 8.0, s.current_a))
            drv.step()
            worst = max(worst, abs(drv.true_angle_deg - start))
        return worst

    assert drift_after_kick(make_law("tuned-current", unit, dz, temperature_c=temp)) < 0.05
    # the angle-only law holds the voltage: the same excess current moves the plate
    assert drift_after_kick(make_law("tuned", unit, dz, temperature_c=temp)) > 0.1
