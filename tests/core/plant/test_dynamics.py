import numpy as np
import pytest

from core.design.presets import THESIS_MODELS
from core.plant import nominal_unit
from core.plant.linearize import linearize, linearize_discrete
from hardware.simulated import SimulatedThrottle


def _hold(sim: SimulatedThrottle, voltage: float, n: int) -> np.ndarray:
    theta, _ = sim.run_open_loop(np.full(n, voltage))
    return theta


def test_end_stops_hold():
    sim = SimulatedThrottle(noise=False)
    theta = _hold(sim, 12.0, 1000)
    assert theta[-1] == pytest.approx(90.0, abs=1e-9)
    assert np.max(theta) <= 90.0 + 1e-9
    theta = _hold(sim, -12.0, 1000)
    assert theta[-1] == pytest.approx(-0.5, abs=1e-9)
    assert np.min(theta) >= -0.5 - 1e-9


def test_stuck_plate_does_not_creep():
    sim = SimulatedThrottle(noise=False)
    _hold(sim, 1.3, 1500)  # moves above the dead-zone and sticks
    _hold(sim, 1.3 - 0.03, 50)  # a reversal smaller than stop + break-away: it sticks
    assert sim.stuck
    before = sim.true_angle_deg
    theta = _hold(sim, 1.3 - 0.03, 3000)
    assert np.ptp(theta) == 0.0
    assert sim.true_angle_deg == before


def test_current_limit():
    sim = SimulatedThrottle(noise=False, start_deg=45.0)
    sim.jam()
    _, current = sim.run_open_loop(np.full(300, 12.0))
    assert np.max(current) == pytest.approx(5.0)


def test_linearisation_matches_static_gain_of_the_spring_map():
    u = nominal_unit()
    model = linearize(u, 20.0)
    # continuous dc gain = Km / (R K)
    assert model.dc_gain() == pytest.approx(92.18, rel=1e-3)
    disc = linearize_discrete(u, 20.0)
    assert disc.dc_gain() == pytest.approx(model.dc_gain(), rel=1e-9)
    assert np.all(np.abs(np.linalg.eigvals(disc.A)) < 1)
    with pytest.raises(ValueError, match="limp-home band"):
        linearize(u, 17.6)


@pytest.mark.parametrize(
    ("ref", "angle"),
    [(THESIS_MODELS["above"], 20.0), (THESIS_MODELS["below"], 15.0)],
    ids=["above", "below"],
)
def test_frequency_response_matches_appendix_a(ref, angle):
    w = np.logspace(np.log10(5), np.log10(300), 80)
    lin = linearize_discrete(nominal_unit(), angle)
    ratio = lin.frequency_response(w) / ref.frequency_response(w)
    assert np.max(np.abs(20 * np.log10(np.abs(ratio)))) <= 2.0
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) <= 15.0


def test_hot_unit_has_lower_static_gain():
    u = nominal_unit()
    g20 = linearize(u, 20.0, temperature_c=20.0).dc_gain()
    g120 = linearize(u, 20.0, temperature_c=120.0).dc_gain()
    assert g120 / g20 == pytest.approx(1 / 1.39, rel=1e-6)
    # and in simulation: a voltage 0.1 V beyond the (hot) edge moves the plate less
    hot = SimulatedThrottle(noise=False, temperature_c=120.0)
    cold = SimulatedThrottle(noise=False, temperature_c=20.0)
    assert _hold(hot, 1.6, 1500)[-1] < _hold(cold, 1.6, 1500)[-1]


def test_motor_off_returns_to_limp_home_from_both_stops():
    for start in (90.0, -0.5):
        sim = SimulatedThrottle(noise=False, start_deg=start)
        sim.disable()
        theta = _hold(sim, 0.0, 1000)
        assert abs(theta[-1] - 17.5) < 0.2
