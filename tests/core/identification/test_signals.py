import math

import numpy as np
import pytest

from core.identification import signals as sg


def test_interface_next_call_reset_and_hold_final_value():
    s = sg.ramp(0.0, 1.0, 0.004)  # 4 samples: 0, 1/3, 2/3, 1
    assert s.n_samples == 4
    got = [s.next() for _ in range(6)]
    assert got[:4] == pytest.approx([0.0, 1 / 3, 2 / 3, 1.0])
    assert got[4:] == [1.0, 1.0] and s.done
    assert s(2) == pytest.approx(2 / 3) and s(-5) == 0.0 and s(99) == 1.0
    s.reset()
    assert s.index == 0 and s.next() == 0.0
    with pytest.raises(ValueError):
        s.array()[0] = 3.0  # read-only


def test_up_down_sweep_turns_at_the_top_with_the_rate():
    s = sg.up_down_sweep(-2.0, 1.5, rate_v_per_s=0.5, hold_s=0.2)
    u = s.array()
    assert u.max() == pytest.approx(1.5) and u[0] == u[-1] == -2.0
    slope = np.diff(u)[np.abs(np.diff(u)) > 0] / s.h_s
    assert np.allclose(np.abs(slope), 0.5, rtol=1e-3)
    assert s.duration_s == pytest.approx(2 * 3.5 / 0.5 + 3 * 0.2, abs=0.01)


def test_triangle_extremes_slope_and_end():
    s = sg.triangle(1.4, 0.1, period_s=2.0, n_periods=3)
    u = s.array()
    assert u.max() == pytest.approx(1.5) and u.min() == pytest.approx(1.3)
    assert u[0] == pytest.approx(1.4) and u[-1] == pytest.approx(1.4)
    assert np.allclose(np.abs(np.diff(u)) / s.h_s, 4 * 0.1 / 2.0, rtol=1e-9)
    assert np.count_nonzero(np.diff(np.sign(np.diff(u))) != 0) == 6  # reversals


def test_steps_levels_and_holds():
    s = sg.steps([0.0, 1.0, -1.0], [0.01, 0.02, 0.03])
    u = s.array()
    assert u.size == 60 and np.all(u[:10] == 0) and np.all(u[10:30] == 1) and np.all(u[30:] == -1)
    with pytest.raises(sg.SignalError, match="hold times"):
        sg.steps([0.0, 1.0], [0.1])


def test_mls_is_maximum_length_with_two_valued_autocorrelation():
    for order in (5, 9, 11):
        bits = sg.mls(order, seed=3)
        n = 2**order - 1
        assert bits.size == n and int(bits.sum()) == 2 ** (order - 1)
        x = 2.0 * bits - 1.0
        circ = np.array([x @ np.roll(x, k) for k in range(1, min(40, n))])
        assert np.all(circ == -1.0)


def test_prbs_levels_clock_and_bandwidth():
    assert sg.prbs_clock_samples(300.0, 1e-3) == 9
    assert sg.prbs_clock_samples(400.0, 1e-3) == 6
    p = sg.Prbs(0.1, 60000, bias_v=1.3, bandwidth_rad_s=300.0, seed=7)
    u = p.array()
    assert set(np.round(np.unique(u), 12)) == {1.2, 1.4}
    changes = np.flatnonzero(np.diff(u) != 0) + 1
    assert np.all(changes % p.clock_samples == 0)
    # spectrum: the -3 dB point lies near the bandwidth (sinc² shape)
    x = u - u.mean()
    spec = np.abs(np.fft.rfft(x)) ** 2
    w = np.fft.rfftfreq(x.size, 1e-3) * 2 * np.pi
    low = spec[(w > 5) & (w < 60)].mean()
    at_bw = spec[(w > 270) & (w < 330)].mean()
    assert 0.35 < at_bw / low < 0.7
    # deterministic and seed-dependent
    assert np.array_equal(u, sg.Prbs(0.1, 60000, 1.3, 300.0, seed=7).array())
    assert not np.array_equal(u, sg.Prbs(0.1, 60000, 1.3, 300.0, seed=8).array())


def test_sine_set_whole_periods_and_snapped_frequencies():
    omegas = [5.0, 37.0, 120.0, 300.0]
    s = sg.SineSet(omegas, amplitude_v=0.1, bias_v=1.3, settle_s=0.2, min_measure_s=0.5)
    u = s.array()
    for seg, w in zip(s.segments, omegas, strict=True):
        assert abs(seg.omega_rad_s - w) / w < 0.02
        win = u[seg.measure_slice] - 1.3
        k = np.arange(seg.measure_slice.start, seg.measure_slice.stop) - seg.start
        assert seg.n_measure * s.h_s >= 0.5 - 1e-3 or seg.n_periods == 3
        # whole periods: the sine sums to zero and its correlation with itself is N/2
        ph = seg.omega_rad_s * s.h_s * k
        assert abs(win.sum()) < 1e-9
        assert (win @ np.sin(ph)) == pytest.approx(0.1 * seg.n_measure / 2, rel=1e-9)
        assert seg.n_periods * 2 * math.pi / seg.omega_rad_s == pytest.approx(
            seg.n_measure * s.h_s, rel=1e-12
        )
        assert seg.n_settle * s.h_s >= 0.2
    assert s.n_samples == sum(seg.n_settle + seg.n_measure for seg in s.segments)
    with pytest.raises(sg.SignalError, match="outside"):
        sg.SineSet([4000.0], 0.1)


def test_dither_and_sum():
    base = sg.constant(1.0, 0.2)
    d = sg.with_dither(base, 0.05, frequency_hz=100.0)
    x = d.array() - 1.0
    assert set(np.round(np.unique(x), 12)) == {-0.05, 0.05}
    assert abs(x.mean()) < 1e-12
    r = sg.with_dither(base, 0.05, frequency_hz=None, seed=1).array() - 1.0
    assert np.all(np.abs(r) <= 0.05) and r.std() > 0.02
    longer = base + sg.constant(2.0, 0.3)
    assert longer.n_samples == 300 and longer(250) == pytest.approx(3.0)


def test_bad_parameters_name_themselves():
    with pytest.raises(sg.SignalError, match="amplitude_v"):
        sg.Prbs(-1.0, 100, clock_samples=2)
    with pytest.raises(sg.SignalError, match="high_v"):
        sg.up_down_sweep(1.0, 0.0, 1.0)
    with pytest.raises(sg.SignalError, match="h_s"):
        sg.constant(0.0, 1.0, h_s=0.0)
