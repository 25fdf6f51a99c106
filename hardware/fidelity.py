"""Fidelity checks of a simulated unit against the thesis (SPEC §4), run as bench experiments.

Each check drives a :class:`SimulatedThrottle` the way the thesis drove its bench and
measures what the thesis measured:

* a slow up-and-down voltage sweep on each side: the dead-zone edges by fitting the
  static branches ``θ − θ0 = K (u − b)`` (eq. 5.1) in both directions and averaging,
  the small-signal static gains ``K`` near the dead-zone, and limp-home at motor off;
* the linearised unit's frequency response against the thesis' Appendix A models;
* a slow triangle wave around an operating point on each side: friction break-away and
  stop voltages from where the plate starts and stops moving;
* the time to return to limp-home with the motor off from both end stops.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass

import numpy as np

from core.design.model import DiscreteModel
from core.design.presets import THESIS_MODELS
from core.plant import UnitParams
from core.plant.linearize import linearize_discrete
from hardware.simulated import SimulatedThrottle

#: linearisation points near the dead-zone, as offsets from limp-home [deg]
ABOVE_OFFSET_DEG = 2.5
BELOW_OFFSET_DEG = -2.5


@dataclass(frozen=True)
class SweepResult:
    limp_home_deg: float
    b_u_v: float
    b_l_v: float
    hysteresis_u_v: float
    hysteresis_l_v: float
    gain_above_deg_per_v: float
    gain_below_deg_per_v: float


@dataclass(frozen=True)
class FrictionResult:
    breakaway_v: float
    stop_v: float


@dataclass(frozen=True)
class FrequencyCheck:
    max_db: float
    max_deg: float
    w_rad_s: np.ndarray
    sim: np.ndarray
    thesis: np.ndarray


@dataclass(frozen=True)
class FidelityReport:
    """Everything ``throttlelab sim check`` prints."""

    unit: str
    temperature_c: float
    limp_home_deg: float
    b_u_v: float
    b_l_v: float
    gain_above_deg_per_v: float
    gain_below_deg_per_v: float
    fr_above_max_db: float
    fr_above_max_deg: float
    fr_below_max_db: float
    fr_below_max_deg: float
    breakaway_above_v: float
    breakaway_below_v: float
    stop_above_v: float
    stop_below_v: float
    return_to_limp_home_s: float
    return_from_upper_stop_s: float
    return_from_lower_stop_s: float

    def as_dict(self) -> dict[str, float | str]:
        return asdict(self)


def _ramp(levels: list[float], rate_v_per_s: float, h: float) -> np.ndarray:
    parts = []
    for a, b in itertools.pairwise(levels):
        n = max(2, round(abs(b - a) / rate_v_per_s / h))
        parts.append(np.linspace(a, b, n, endpoint=False))
    parts.append(np.array([levels[-1]]))
    return np.concatenate(parts)


def _record(sim: SimulatedThrottle, u: np.ndarray) -> np.ndarray:
    """Apply ``u`` sample by sample through the driver; returns sensor-1 angles [deg]."""
    out = np.empty_like(u)
    for k, v in enumerate(u):
        out[k] = sim.read().sensor1_deg
        sim.write(float(v))
        sim.step()
    return out


def _branch_fit(
    u: np.ndarray, y: np.ndarray, du: np.ndarray, sel: np.ndarray
) -> tuple[float, float, float]:
    """Fit ``u = b + y/K + s·dir`` on the selected samples; returns (b, K, s)."""
    direction = np.sign(du[sel])
    X = np.column_stack([np.ones(sel.sum()), y[sel], direction])
    coef, *_ = np.linalg.lstsq(X, u[sel], rcond=None)
    b, inv_k, s = coef
    return float(b), float(1.0 / inv_k), float(s)


def _sweep_side(
    sim: SimulatedThrottle, limp: float, direction: float, rate_v_per_s: float, reach_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Ramp the voltage away from 0 until the plate is ``reach_deg`` past limp-home, then
    back to 0; returns the voltages and the angle offsets. The ramp runs 20 times faster
    while the plate is within 0.5° of limp-home (nothing to measure there)."""
    h = sim.period_s
    slow = direction * rate_v_per_s * h
    fast = 20.0 * slow
    limit = sim.unit.voltage_limit_v
    us: list[float] = []
    ys: list[float] = []
    v = 0.0
    going_out = True
    while True:
        y = sim.read().sensor1_deg - limp
        us.append(v)
        ys.append(y)
        sim.write(v)
        sim.step()
        if going_out:
            if direction * y >= reach_deg or abs(v) >= limit:
                going_out = False
            else:
                v += fast if direction * y < 0.5 else slow
        else:
            v -= fast if direction * y < 0.5 else slow
            if direction * v <= 0.0:
                break
    return np.asarray(us), np.asarray(ys)


def sweep_check(
    unit: UnitParams | str = "nominal", *, seed: int = 0, temperature_c: float = 20.0
) -> SweepResult:
    """Slow out-and-back voltage sweeps on each side of the dead-zone."""
    sim = SimulatedThrottle(unit, seed=seed, temperature_c=temperature_c)
    rest = _record(sim, np.zeros(200))
    limp = float(np.mean(rest[50:]))
    results = {}
    for side, direction, rate, window in (
        ("above", 1.0, 0.01, (1.0, 4.0)),
        ("below", -1.0, 0.025, (-3.5, -1.0)),
    ):
        u, y = _sweep_side(sim, limp, direction, rate, reach_deg=abs(window[0]) + 1.5 + 3.0)
        du = np.gradient(u)
        lo, hi = window
        sel = (y > lo) & (y < hi) & (du != 0)
        if sel.sum() < 20:
            raise ValueError(f"sweep {side}: too few samples in the fit window {window} deg")
        b, k, s = _branch_fit(u, y, du, sel)
        results[side] = (b, k, 2.0 * s)
    return SweepResult(
        limp_home_deg=limp,
        b_u_v=results["above"][0],
        b_l_v=results["below"][0],
        hysteresis_u_v=results["above"][2],
        hysteresis_l_v=results["below"][2],
        gain_above_deg_per_v=results["above"][1],
        gain_below_deg_per_v=results["below"][1],
    )


def frequency_check(
    unit: UnitParams,
    thesis_model: DiscreteModel,
    angle_deg: float,
    w_rad_s: np.ndarray | None = None,
    temperature_c: float | None = None,
) -> FrequencyCheck:
    """Largest magnitude [dB] and phase [deg] difference to a thesis model."""
    w = np.logspace(np.log10(5.0), np.log10(300.0), 60) if w_rad_s is None else w_rad_s
    lin = linearize_discrete(unit, angle_deg, thesis_model.h_s, temperature_c)
    sim = lin.frequency_response(w)
    ref = thesis_model.frequency_response(w)
    ratio = sim / ref
    return FrequencyCheck(
        max_db=float(np.max(np.abs(20 * np.log10(np.abs(ratio))))),
        max_deg=float(np.max(np.abs(np.degrees(np.angle(ratio))))),
        w_rad_s=w,
        sim=sim,
        thesis=ref,
    )


def friction_check(
    unit: UnitParams | str,
    center_v: float,
    amplitude_v: float,
    period_s: float,
    *,
    periods: int = 3,
    temperature_c: float = 20.0,
) -> FrictionResult:
    """Triangle wave around ``center_v``: break-away and stop voltages.

    The plate's motion is watched on its true angle (a perfect angle sensor): a sample
    is "moving" when the angle changed. While moving, the branches ``u = u_static(θ) ±
    v_stop`` (sign = direction of motion) are fitted with a common local slope: the stop
    (kinetic) voltage is half their gap. At each reversal the plate sticks and needs the
    voltage to change by ``v_stop + v_breakaway`` before it moves the other way: the
    break-away voltage is the mean reversal dwell minus the stop voltage.
    """
    sim = SimulatedThrottle(unit, noise=False, temperature_c=temperature_c)
    h = sim.period_s
    settle = _ramp([0.0, center_v - amplitude_v], 0.5, h)
    sim.run_open_loop(np.concatenate([settle, np.full(1000, center_v - amplitude_v)]))
    quarter = [center_v - amplitude_v, center_v + amplitude_v]
    levels = [*quarter * periods, center_v - amplitude_v]
    u = _ramp(levels, 2 * amplitude_v / (period_s / 2), h)
    theta = np.empty_like(u)
    for k, v in enumerate(u):
        sim.write(float(v))
        sim.step()
        theta[k] = sim.true_angle_deg
    step = np.diff(theta, prepend=theta[0])
    moving = np.abs(step) > 1e-9
    direction = np.sign(step)
    skip = len(u) // (4 * periods)  # the first quarter period is a transient
    sel = moving.copy()
    sel[:skip] = False
    if sel.sum() < 10 or len(set(direction[sel].tolist())) < 2:
        raise ValueError("triangle test: the plate hardly moved; raise the amplitude")
    X = np.column_stack([np.ones(sel.sum()), theta[sel], direction[sel]])
    coef, *_ = np.linalg.lstsq(X, u[sel], rcond=None)
    stop = float(coef[2])
    starts = np.flatnonzero(moving[1:] & ~moving[:-1]) + 1
    stops = np.flatnonzero(~moving[1:] & moving[:-1]) + 1
    dwells = []
    for k0 in stops[stops > skip]:
        later = starts[starts > k0]
        if later.size and direction[later[0]] == -direction[k0 - 1]:
            dwells.append(abs(u[later[0]] - u[k0]))
    if len(dwells) < 2:
        raise ValueError("triangle test saw fewer than two reversals; raise the amplitude")
    breakaway = float(np.mean(dwells)) - stop
    return FrictionResult(breakaway_v=breakaway, stop_v=stop)


def return_time_check(
    unit: UnitParams | str, start_deg: float, *, band_deg: float = 0.5, max_s: float = 3.0
) -> float:
    """Seconds until the plate, released with the motor off, stays within ``band_deg``."""
    sim = SimulatedThrottle(unit, noise=False, start_deg=start_deg)
    limp = sim.unit.limp_home_deg
    sim.disable()
    n = round(max_s / sim.period_s)
    theta, _ = sim.run_open_loop(np.zeros(n))
    outside = np.flatnonzero(np.abs(theta - limp) > band_deg)
    if outside.size == 0:
        return 0.0
    if outside[-1] == n - 1:
        return float("inf")
    return float((outside[-1] + 1) * sim.period_s)


def full_check(
    unit: UnitParams | str = "nominal", *, seed: int = 0, temperature_c: float = 20.0
) -> FidelityReport:
    """All fidelity checks on one unit."""
    sim = SimulatedThrottle(unit, seed=seed, temperature_c=temperature_c)
    params = sim.unit
    sweep = sweep_check(params, seed=seed, temperature_c=temperature_c)
    fr_a = frequency_check(
        params,
        THESIS_MODELS["above"],
        params.limp_home_deg + ABOVE_OFFSET_DEG,
        temperature_c=temperature_c,
    )
    fr_b = frequency_check(
        params,
        THESIS_MODELS["below"],
        params.limp_home_deg + BELOW_OFFSET_DEG,
        temperature_c=temperature_c,
    )
    f_above = friction_check(params, sweep.b_u_v + 0.15, 0.08, 16.0, temperature_c=temperature_c)
    f_below = friction_check(params, sweep.b_l_v - 0.5, 0.45, 12.0, temperature_c=temperature_c)
    up = return_time_check(params, params.upper_stop_deg)
    low = return_time_check(params, params.lower_stop_deg)
    return FidelityReport(
        unit=params.serial,
        temperature_c=temperature_c,
        limp_home_deg=sweep.limp_home_deg,
        b_u_v=sweep.b_u_v,
        b_l_v=sweep.b_l_v,
        gain_above_deg_per_v=sweep.gain_above_deg_per_v,
        gain_below_deg_per_v=sweep.gain_below_deg_per_v,
        fr_above_max_db=fr_a.max_db,
        fr_above_max_deg=fr_a.max_deg,
        fr_below_max_db=fr_b.max_db,
        fr_below_max_deg=fr_b.max_deg,
        breakaway_above_v=f_above.breakaway_v,
        breakaway_below_v=f_below.breakaway_v,
        stop_above_v=f_above.stop_v,
        stop_below_v=f_below.stop_v,
        return_to_limp_home_s=max(up, low),
        return_from_upper_stop_s=up,
        return_from_lower_stop_s=low,
    )
