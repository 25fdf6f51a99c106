"""Two-degree-of-freedom tracking (core.control.trajectory) against the simulator's physics."""

import numpy as np
import pytest

from core.control import DeadZone
from core.control.factory import make_law, tuned_designs
from core.control.feedforward import feedforward, feedforward_step
from core.control.inverse import InverseModel
from core.control.law import ControlLaw, LawConfig
from core.control.plan import trajectory_bandwidth, trajectory_matrices
from core.plant import nominal_unit, resolve_unit
from core.plant.linearize import linearize_discrete
from hardware.simulated import SimulatedThrottle


def _frictionless():
    return nominal_unit().with_changes(
        static_friction_above_nm=0.0,
        kinetic_friction_above_nm=0.0,
        static_friction_below_nm=0.0,
        kinetic_friction_below_nm=0.0,
    )


def test_trajectory_filter_is_a_unit_gain_fourth_order_lag():
    phi, gam = trajectory_matrices(300.0, 1e-3)
    x = np.zeros(4)
    out = []
    for _ in range(200):
        x = phi @ x + gam * 1.0
        out.append(x[0])
    out = np.array(out)
    assert out[-1] == pytest.approx(1.0, abs=1e-6)
    assert np.all(np.diff(out) >= -1e-12)  # critically damped: no overshoot
    # 10→90 % of (w/(s+w))^4: the Erlang-4 distribution's 90 % and 10 % points differ
    # by 4.93/w (16.4 ms at 300 rad/s); sampled at 1 ms
    t10 = np.argmax(out >= 0.1)
    t90 = np.argmax(out >= 0.9)
    assert abs((t90 - t10) * 1e-3 - 4.93 / 300.0) <= 1e-3
    assert trajectory_bandwidth(12.0, 300.0, 3.0, 0.5) == pytest.approx(150.0)
    assert trajectory_bandwidth(1.0, 300.0, 3.0, 0.5) == 300.0
    with pytest.raises(ValueError, match="bandwidth"):
        trajectory_matrices(0.0, 1e-3)


@pytest.mark.parametrize(
    ("start", "end", "w_rad_s", "per_sample"),
    [
        (25.0, 30.0, 150.0, False),
        (25.0, 30.0, 150.0, True),
        (8.0, 12.0, 150.0, False),
        (8.0, 12.0, 150.0, True),
        (20.0, 14.0, 80.0, True),
    ],
)
def test_the_inverse_drives_a_frictionless_plate_along_the_trajectory(
    start, end, w_rad_s, per_sample
):
    """Open loop, no noise, no friction: the feed-forward alone moves the simulated plate
    on the planned trajectory (the inverse is the simulator's physics, through the
    dead-zone too: there only the per-sample inverse keeps within 10 %; the continuous
    one sampled at the points loses the band's kink between samples, 1.75° worst)."""
    unit = _frictionless()
    inv = InverseModel.from_unit(unit)
    model = inv.pack()
    dz, b_u, b_l = unit.limp_home_deg, unit.b_u_v, unit.b_l_v
    drv = SimulatedThrottle(unit, seed=0, noise=False)
    x = np.array([start, 0.0, 0.0, 0.0])
    hold_v = feedforward(start, 0, 0, 0, dz, b_u, b_l, model)[0]
    for _ in range(800):  # settle at the start on the static voltage
        drv.write(hold_v)
        drv.step()
    assert drv.true_angle_deg == pytest.approx(start, abs=0.02)
    phi, gam = trajectory_matrices(w_rad_s, 1e-3)
    worst = 0.0
    clipped = 0
    for _ in range(300):
        x1 = phi @ x + gam * end
        if per_sample:
            v = feedforward_step(x[:3].copy(), x1[:3].copy(), 1e-3, dz, b_u, b_l, model)
        else:
            v, _ = feedforward(x[0], x[1], x[2], x[3], dz, b_u, b_l, model)
        clipped += abs(v) > unit.voltage_limit_v  # the law clips it the same way
        drv.write(float(np.clip(v, -unit.voltage_limit_v, unit.voltage_limit_v)))
        drv.step()
        x = x1
        worst = max(worst, abs(drv.true_angle_deg - x[0]))
    # open loop, errors only decay with the plant's own poles: what is left is the
    # sampled inverse's approximation (the back-EMF of the mean speed, the acceleration
    # at the sample points), most where the demand kinks in the overlap band
    assert worst < 0.1 * abs(end - start)
    assert clipped <= 2  # only the band crossing asks for more than the motor has

    assert drv.true_angle_deg == pytest.approx(end, abs=0.05)


def test_fitting_to_a_units_models_gives_back_its_physics():
    """Given R and L, the fit to a spread unit's linearisations above and below recovers
    its inertia, motor constant and per-side stiffness and damping, from a start at the
    nominal unit (the spread moves the springs' gains by up to ±20 %)."""
    unit = resolve_unit("spread:0:3")
    a = linearize_discrete(unit, unit.limp_home_deg + 2.5, 1e-3)
    b = linearize_discrete(unit, unit.limp_home_deg - 2.5, 1e-3)
    start = InverseModel.from_unit(nominal_unit())
    inv = InverseModel.fit_to_models(
        (a.A, a.B, a.C), (b.A, b.B, b.C), 1e-3, unit.resistance_ohm, unit.inductance_h,
        start, 0.03, 0.2,
    )  # fmt: skip
    ref = InverseModel.from_unit(unit)
    for name in (
        "inertia_kgm2",
        "torque_constant_nm_per_a",
        "damping_above_nms",
        "damping_below_nms",
    ):
        assert getattr(inv, name) == pytest.approx(getattr(ref, name), rel=1e-4), name

    # the linear springs' slopes are the unit's maps near limp-home, not the start's
    def slope(m, side):
        offs, volts = (
            (m.rise_above_deg, m.rise_above_v) if side == "above"
            else (m.rise_below_deg, m.rise_below_v)
        )  # fmt: skip
        return (volts[1] - volts[0]) / (offs[1] - offs[0])

    for side in ("above", "below"):
        assert slope(inv, side) == pytest.approx(slope(ref, side), rel=1e-3)
        assert slope(start, side) != pytest.approx(slope(ref, side), rel=0.02)


def test_a_trajectory_law_needs_an_inverse_and_valid_settings():
    unit = nominal_unit()
    a, b = tuned_designs(unit)
    dz = DeadZone(unit.b_u_v, unit.b_l_v, unit.limp_home_deg)
    with pytest.raises(ValueError, match="inverse model"):
        ControlLaw(a, b, dz, LawConfig(trajectory_rad_s=300.0, shared_observer=True))
    with pytest.raises(ValueError, match="hold_window"):
        LawConfig(trajectory_rad_s=300.0, hold_window=1)


def _settle(law, drv, reference, n):
    v = 0.0
    held = []
    for _ in range(n):
        y = drv.read().sensor1_deg
        v = law.update(y, reference)
        drv.write(v)
        drv.step()
        held.append(law.holding)
    return v, held


def test_the_hold_engages_below_only_and_releases_bumplessly():
    unit = nominal_unit()
    dz = DeadZone(unit.b_u_v, unit.b_l_v, unit.limp_home_deg)
    law = make_law("tuned", unit, dz)
    drv = SimulatedThrottle(unit, seed=1)
    law.reset(drv.read().sensor1_deg)
    _, held = _settle(law, drv, 10.0, 600)
    assert any(held), "a settled plate below the dead-zone is held"
    assert abs(drv.true_angle_deg - 10.0) < 0.05
    v_hold = law.telemetry[0]
    # a new reference releases the hold at once; the first voltage is the loop's, from
    # the frozen states, near the held one (bumpless: no jump of the edge's size)
    y = drv.read().sensor1_deg
    v = law.update(y, 11.0)
    assert not law.holding
    assert abs(v - v_hold) < 1.0
    _, held = _settle(law, drv, 30.0, 600)
    assert not any(held[-300:]), "never held above the dead-zone (too little friction)"
    assert abs(drv.true_angle_deg - 30.0) < 0.05
