"""Limit-cycle prediction on loops whose phase crossovers are known in closed form."""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest

from core.analysis import (
    DescribingFunctionError,
    HardCompensationOffset,
    SoftCompensationOffset,
    closed_loop_gain,
    find_limit_cycles,
    frequency_response,
)

B_L, B_U = -1.20, 1.05
ABS_C = B_U - B_L
s = ct.tf("s")


def numeric_n(nl, amplitude):
    df = ct.describing_function(nl, [amplitude], num_points=20001, try_method=False)
    return float(np.real(df)[0])


def test_third_order_phase_crossover_and_region_one_amplitude():
    # G = K/(s/w0 + 1)^3: phase -180° at w0·sqrt(3), where G = -K/8
    k_gain, w0 = 1.0, 100.0
    nl = HardCompensationOffset(B_L, B_U, 0.5)
    result = find_limit_cycles(k_gain / (s / w0 + 1) ** 3, nl)
    assert len(result.cycles) == 1
    cycle = result.cycles[0]
    assert cycle.frequency_rad_s == pytest.approx(w0 * math.sqrt(3), rel=1e-9)
    assert cycle.loop_gain == pytest.approx(-k_gain / 8, rel=1e-9)
    # A <= |OF|: N = 2|c|/(pi A) = 8/K  ->  A = |c| K / (4 pi)
    assert cycle.amplitude_deg == pytest.approx(ABS_C * k_gain / (4 * math.pi), rel=1e-9)
    # -1/N(A) runs from 0 to -inf as A grows and leaves the encircled segment (-K/8, 0)
    assert cycle.stable
    assert result.loop_stable is True


def test_third_order_region_two_amplitude_against_numeric_describing_function():
    k_gain = 20.0
    nl = HardCompensationOffset(B_L, B_U, 0.5)
    (cycle,) = find_limit_cycles(k_gain / (s / 100 + 1) ** 3, nl).cycles
    assert cycle.amplitude_deg > 0.5  # the second region
    assert numeric_n(nl, cycle.amplitude_deg) == pytest.approx(8 / k_gain, rel=0.01)
    assert cycle.stable


def test_positive_and_negative_crossings_with_the_two_centrings():
    # G = K s/(s+1)^4: phase 90° - 4·atan(w): 0° at tan(22.5°) = sqrt2 - 1, -180° at sqrt2 + 1
    k_gain = 5.0
    loop = k_gain * s / (s + 1) ** 4
    true_c = find_limit_cycles(loop, HardCompensationOffset(B_L, B_U, 0.5, "true")).cycles
    est_c = find_limit_cycles(loop, HardCompensationOffset(B_L, B_U, 0.5, "estimate")).cycles
    assert [c.frequency_rad_s for c in true_c] == [pytest.approx(math.sqrt(2) + 1, rel=1e-8)]
    assert [c.frequency_rad_s for c in est_c] == [pytest.approx(math.sqrt(2) - 1, rel=1e-8)]
    w = math.sqrt(2) - 1
    assert est_c[0].loop_gain == pytest.approx(k_gain * w / (1 + w**2) ** 2, rel=1e-8)
    assert est_c[0].describing_gain < 0 < true_c[0].describing_gain
    assert true_c[0].stable and est_c[0].stable


def test_one_stable_and_one_unstable_intersection():
    """Relay with dead-zone (N peaks at A = d·sqrt2) against G = 4/(s+1)^3."""
    height, dead = 1.0, 0.2

    def relay_with_dead_zone(amp):
        amp = np.asarray(amp, dtype=float)
        root = np.sqrt(np.clip(1 - (dead / amp) ** 2, 0.0, None))
        return np.where(amp > dead, 4 * height / (math.pi * amp) * root, 0.0)

    result = find_limit_cycles(
        4.0 / (s + 1) ** 3, relay_with_dead_zone, amplitude_deg=np.logspace(-2, 2, 4001)
    )
    # N(A) = 2 (G = -1/2 at w = sqrt3): (16/pi^2) u (1 - d^2 u) = 4 with u = 1/A^2
    disc = math.sqrt(1 - 4 * dead**2 * math.pi**2 / 4)
    u_roots = sorted([(1 + disc) / (2 * dead**2), (1 - disc) / (2 * dead**2)])
    expected = sorted(1 / math.sqrt(u) for u in u_roots)
    assert [c.amplitude_deg for c in result.cycles] == pytest.approx(expected, rel=1e-8)
    assert all(c.frequency_rad_s == pytest.approx(math.sqrt(3)) for c in result.cycles)
    small, large = result.cycles
    assert not small.stable  # -1/N moves toward 0, into the encircled segment: grows away
    assert large.stable  # -1/N moves out of the encircled segment: the cycle attracts


def test_closed_loop_gain_matches_feedback_and_known_crossover():
    # P = 1/(s+1)^3, C = k: G = 1/((s+1)^3 + k); real at w = sqrt3 where G = 1/(k - 8)
    plant = 1 / (s + 1) ** 3
    loop = closed_loop_gain(plant, 4.0)
    omega = np.logspace(-1, 2, 50)
    expected = frequency_response(ct.feedback(plant, 4.0), omega)
    np.testing.assert_allclose(loop(omega), expected, rtol=1e-10)
    (cycle,) = find_limit_cycles(
        loop, HardCompensationOffset(B_L, B_U, 1.0), omega_rad_s=omega
    ).cycles
    assert cycle.frequency_rad_s == pytest.approx(math.sqrt(3), rel=1e-8)
    assert cycle.loop_gain == pytest.approx(-0.25, rel=1e-8)
    assert cycle.amplitude_deg == pytest.approx(2 * ABS_C / (math.pi * 4.0), rel=1e-8)
    unstable = closed_loop_gain(plant, ct.tf([10.0], [1.0]))
    assert unstable.is_stable is False and loop.is_stable is None  # a float C: unknown


def test_discrete_loop_against_python_control_margins():
    h = 1e-3
    plant = ct.c2d(150 / ((s / 60 + 1) * (s / 400 + 1)), h)
    # PI (0.02 z - 0.019)/(z - 1) with a lead-lag (z - 0.5)/z
    controller = ct.tf(np.polymul([0.02, -0.019], [1, -0.5]), [1, -1, 0], h)
    loop = closed_loop_gain(plant, controller)
    assert loop.nyquist_rad_s == pytest.approx(math.pi / h)
    assert loop.is_stable is True
    g_sys = loop.system
    gm, _, _, w_pc, _, _ = ct.stability_margins(g_sys)
    nl = HardCompensationOffset(B_L, B_U, 0.5)
    result = find_limit_cycles(loop, nl)
    negative = [c for c in result.cycles if c.loop_gain < 0]
    assert negative, "G of a loop with a lag crosses the negative real axis"
    first = min(negative, key=lambda c: abs(c.frequency_rad_s - w_pc))
    assert first.frequency_rad_s == pytest.approx(w_pc, rel=1e-4)
    assert first.describing_gain == pytest.approx(gm, rel=1e-4)  # N = 1/|G| at crossover
    assert numeric_n(nl, first.amplitude_deg) == pytest.approx(gm, rel=0.01)
    assert first.stable
    # a sampled loop is real at the Nyquist frequency too: G(z = -1) < 0 gives a
    # small cycle there, unstable (-1/N enters the encircled segment as A grows)
    at_nyquist = [c for c in result.cycles if c.frequency_rad_s == pytest.approx(math.pi / h)]
    g_minus_one = complex(g_sys(-1.0)).real
    assert g_minus_one < 0 and len(at_nyquist) == 1
    assert at_nyquist[0].loop_gain == pytest.approx(g_minus_one, rel=1e-9)
    assert not at_nyquist[0].stable


def test_soft_compensation_predicts_a_smaller_cycle_than_hard():
    loop = 20 / (s / 100 + 1) ** 3
    hard = find_limit_cycles(loop, HardCompensationOffset(B_L, B_U, 0.5)).cycles[0]
    soft_nl = SoftCompensationOffset.from_offset(B_L, B_U, 0.5, 1.0)
    soft = find_limit_cycles(loop, soft_nl).cycles[0]
    assert soft.frequency_rad_s == pytest.approx(hard.frequency_rad_s)
    assert numeric_n(soft_nl, soft.amplitude_deg) == pytest.approx(8 / 20, rel=0.01)
    assert soft.stable


def test_plot_data_and_json():
    result = find_limit_cycles(1 / (s / 100 + 1) ** 3, HardCompensationOffset(B_L, B_U, 0.5))
    assert result.nyquist.shape == result.omega_rad_s.shape
    assert result.minus_inverse_n.shape == result.amplitude_deg.shape
    assert np.all(result.minus_inverse_n < 0)
    assert np.all(np.diff(result.minus_inverse_n) < 0)  # toward -inf as A grows
    d = json.loads(json.dumps(result.to_dict()))
    assert set(d["predicted"][0]) == {"amplitude_deg", "frequency_rad_s", "stable"}
    assert len(d["nyquist"]["re"]) == len(d["nyquist"]["omega_rad_s"])


def test_bad_input():
    with pytest.raises(DescribingFunctionError, match="omega_rad_s"):
        find_limit_cycles(lambda w: 1 / (1j * w + 1) ** 3, HardCompensationOffset(B_L, B_U, 0.5))
    with pytest.raises(DescribingFunctionError, match="real"):
        find_limit_cycles(
            1 / (s + 1) ** 3, lambda a: (1 + 1j) / np.asarray(a), omega_rad_s=np.logspace(-1, 1)
        )
    with pytest.raises(DescribingFunctionError, match="SISO"):
        frequency_response(ct.rss(2, 2, 1), [1.0])
