"""Two-degree-of-freedom tracking: a planned trajectory, its model-inverse feed-forward,
and the LQG regulating the deviation from it.

A step in the reference is not handed to the feedback as a step. A critically damped
fourth-order filter turns it into a smooth trajectory ``θ_d(t)`` with continuous
velocity, acceleration and jerk (its bandwidth falls with the square root of the step
size, so large steps do not ask for more than the 12 V the motor has). The plant's
inverse along that trajectory gives the voltage that would move an ideal plate exactly
on it (``J θ̈ = Km i − T_spring(θ) − D θ̇ − F_c sgn θ̇``, ``L i̇ = u − R i − Km θ̇``):

    i_d = (J α_d + D ω_d + T_s(θ_d) + F_c s(ω_d)) / Km
    u_ff = L di_d/dt + R i_d + Km ω_d

with the spring torque from the dead-zone estimates (``b_u``, ``b_l`` and the position,
so the adaptation's estimates move it) plus the spring maps' rise away from limp-home,
falling linearly to zero inside the overlap band. The LQG designs of the two regions
(physical state basis ``[θ, ω, i]``, one shared observer whose matrices switch with the
trajectory's side) see only the deviation ``y − θ_d`` and the voltage beyond the
feed-forward, so the loop's own gains need not make the step: they correct what the
model does not know (friction's stick-slip, gain errors, noise).

Static friction below the dead-zone (seven times that above) makes the last hundredth of
a degree a stick-slip lottery for a feedback loop: a stuck plate is pushed until it
breaks away, and jumps 0.05–0.1° (the loop sees the motion only through the noisy angle
while the excess of static over kinetic friction accelerates it). *Positioning*
(:func:`position_tick`) takes over from the loop once the trajectory has nearly arrived
and the plate has stopped: it holds the plate at the model's friction-free holding
voltage for its angle (the middle of its friction band, so it stays put), and while the
averaged error is beyond ``knock_band_deg`` (``knock_short_band_deg`` short of the
target, where a knock risks overshoot) it knocks the plate toward the target with
bipolar pulses (``+A`` for two samples, then ``-A`` for two, which takes the armature
current back): the excess torque lasts about a millisecond, so a knock moves the plate
0.001–0.06° where a breakaway under feedback moved it 0.05–0.1°. The amplitude starts
just above the estimated static friction and learns from each knock's result. The older
*hold* (hold a settled plate's mean voltage) remains for laws without positioning.

Through the dead-zone the plate cannot move faster than the armature flips its current
by both preloads (``L ΔI / V``, about 6 ms at 12 V): until then it sits at limp-home
against the far spring's preload, whatever a plan says. A plan that runs on meanwhile
leaves the loop 1–1.5° behind it, and the loop's catching up overshot. With
*crossing stop* the plan does what the plate does: it stops at the near edge of the
overlap band, a one-sample current controller drives the armature current to the far
edge's holding value (``b / R``), and the plan starts again from rest at the far edge,
at the bandwidth of what remains of the step. Inside the band the plate goes where the
current puts it, so for a target at or just beyond the band's far edge the flip runs
along a ramp (``CROSS_RAMP_A_MS``) instead of at full voltage, which threw the plate out
of the band at about 110 °/s and past such a target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import njit

from core.control.kernel import C_B_L, C_B_U, C_DZPOS, S_COMP, S_REGION, S_UD, S_V
from core.plant.params import DEG, UnitParams

# inverse-model parameter vector
M_J, M_KM, M_R, M_L, M_DU, M_DL, M_FU, M_FL, M_BAND, M_V0 = range(10)
N_MODEL = 10
# trajectory / hold configuration
(
    T_VMAX,
    T_HOLD_BAND,
    T_HOLD_RELEASE,
    T_HOLD_BELOW,
    T_H,
    T_DISCRETE,
    T_CURRENT,
    T_OBS_RAW,
    T_DITHER_BAND,
    T_KNOCK_BAND,
    T_KNOCK_WIDTH,
    T_KNOCK_WAIT,
    T_KNOCK_GAIN,
    T_KNOCK_SHORT,
    T_TORQUE,
    T_XBAND,
    T_ARM_DECAY,
) = range(17)
N_TCONFIG = 17
# trajectory / hold / positioning state
(
    TS_P,
    TS_V,
    TS_A,
    TS_J,
    TS_TARGET,
    TS_HELD,
    TS_VHOLD,
    TS_K,
    TS_COMP,
    TS_FF,
    TS_KMODE,
    TS_KSEQ,
    TS_KCNT,
    TS_KSIGN,
    TS_KBASE,
    TS_KAMP,
    TS_KE0,
    TS_KSUM,
    TS_DIR,
    TS_XMODE,
    TS_XDONE,
    TS_XCNT,
    TS_XIFAR,
    TS_IM,
    TS_XRAMP,
) = range(25)
N_TSTATE = 25
#: a crossing ends when the armature current is this close to the far side's [A], or
#: after this many samples
CROSS_DONE_A = 0.03
CROSS_MAX = 40
#: a crossing to a target this close beyond the overlap band's far edge [deg] flips the
#: current along a ramp of CROSS_RAMP_A_MS [A/ms]
CROSS_SHORT_DEG = 0.2
CROSS_RAMP_A_MS = 0.06
#: a stuck plate moves when the motor's current exceeds this many times the kinetic
#: friction (the static friction; the thesis' Table 1: 0.31 / 0.22 V below, 0.046 / 0.034 V above)
STATIC_PER_KINETIC = 1.4
#: positioning: a knock's result below this [deg] counts as no motion
KNOCK_NO_MOTION_DEG = 0.004
#: samples after a knock before the plate's rest position is averaged
KNOCK_SETTLE = 3
#: positioning starts once the trajectory is this close to the target [deg, deg/s] and
#: the means of the last two sets of this many samples differ by less than KNOCK_STILL_DEG
KNOCK_NEAR_DEG = 0.05
KNOCK_NEAR_DEG_S = 5.0
KNOCK_STILL = 8
KNOCK_STILL_DEG = 0.012
#: positioning works below this distance under the dead-zone position [deg] (outside
#: the overlap band, where one spring alone holds the plate)
KNOCK_DZ_MARGIN_DEG = 0.6
#: positioning leaves for the loop when the plate is further than this from the target [deg]
KNOCK_RELEASE_DEG = 0.3


@dataclass(frozen=True)
class InverseModel:
    """What the feed-forward knows of the plant (SI units; spring tables in volts).

    ``rise_*`` give the static voltage beyond the dead-zone edge against the offset from
    the dead-zone position (deg → V, both increasing from 0 at offset 0), i.e. the spring
    map without its preload, in motor volts at standstill.
    """

    inertia_kgm2: float
    torque_constant_nm_per_a: float
    resistance_ohm: float
    inductance_h: float
    damping_above_nms: float
    damping_below_nms: float
    friction_above_v: float
    friction_below_v: float
    overlap_half_deg: float
    rise_above_deg: tuple[float, ...]
    rise_above_v: tuple[float, ...]
    rise_below_deg: tuple[float, ...]
    rise_below_v: tuple[float, ...]
    friction_velocity_rad_s: float = 0.05

    @staticmethod
    def from_unit(unit: UnitParams, temperature_c: float | None = None) -> InverseModel:
        """The unit's own physics (its spring maps, motor, damping and kinetic friction)."""
        r = unit.resistance_ohm if temperature_c is None else unit.resistance_at(temperature_c)

        def rise(spring_offsets: tuple[float, ...], torques: tuple[float, ...]):
            v = tuple((t - torques[0]) * r / unit.torque_constant_nm_per_a for t in torques)
            return spring_offsets, v

        ua, uv = rise(unit.spring_upper.offsets_deg, unit.spring_upper.torque_nm)
        la, lv = rise(unit.spring_lower.offsets_deg, unit.spring_lower.torque_nm)
        return InverseModel(
            inertia_kgm2=unit.inertia_kgm2,
            torque_constant_nm_per_a=unit.torque_constant_nm_per_a,
            resistance_ohm=r,
            inductance_h=unit.inductance_h,
            damping_above_nms=unit.damping_above_nms,
            damping_below_nms=unit.damping_below_nms,
            friction_above_v=unit.volts(unit.kinetic_friction_above_nm, temperature_c),
            friction_below_v=unit.volts(unit.kinetic_friction_below_nm, temperature_c),
            overlap_half_deg=max(unit.overlap_deg / 2.0, 0.05),
            rise_above_deg=ua,
            rise_above_v=uv,
            rise_below_deg=la,
            rise_below_v=lv,
        )

    @staticmethod
    def fit_to_models(
        above: tuple[np.ndarray, np.ndarray, np.ndarray],
        below: tuple[np.ndarray, np.ndarray, np.ndarray],
        h_s: float,
        resistance_ohm: float,
        inductance_h: float,
        start: InverseModel,
        friction_above_v: float,
        friction_below_v: float,
        rise_above: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
        rise_below: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
        frequencies_rad_s: np.ndarray | None = None,
    ) -> InverseModel:
        """Physical parameters whose ZOH models match given (identified) models.

        A third-order voltage→angle model has four coefficients, the physics six
        (J, Km, R, L, and K, D per side): with the armature's R and L given (measured,
        or a template's), J, Km and each side's K and D are fitted by least squares to
        the models' frequency responses (log magnitude and phase, 5–300 rad/s, the
        identification's trusted band), both sides at once with one motor and plate.
        ``above``/``below`` are ``(A, B, C)`` of discrete models [deg/V] at ``h_s``;
        ``start`` gives the initial guess (e.g. a template unit's inverse).
        """
        import scipy.optimize

        w = (
            np.logspace(np.log10(5.0), np.log10(300.0), 40)
            if frequencies_rad_s is None
            else np.asarray(frequencies_rad_s, dtype=float)
        )
        z = np.exp(1j * w * h_s)

        def response(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
            n = A.shape[0]
            return np.array([(C @ np.linalg.solve(zk * np.eye(n) - A, B)).item() for zk in z])

        targets = [response(*(np.asarray(x, dtype=float) for x in m)) for m in (above, below)]

        def physical(j: float, km: float, k: float, d: float) -> np.ndarray:
            a = np.array(
                [
                    [0.0, 1.0, 0.0],
                    [-k / j, -d / j, km / j],
                    [0.0, -km / inductance_h, -resistance_ohm / inductance_h],
                ]
            )
            big = np.zeros((4, 4))
            big[:3, :3] = a * h_s
            big[2, 3] = h_s / inductance_h
            e = scipy.linalg.expm(big)
            c = np.array([[1.0 / DEG, 0.0, 0.0]])
            return response(e[:3, :3], e[:3, 3:], c)

        s0 = start
        k_a0 = s0.rise_above_v[1] / s0.rise_above_deg[1] / DEG * s0.torque_constant_nm_per_a
        k_a0 /= s0.resistance_ohm
        k_b0 = s0.rise_below_v[1] / s0.rise_below_deg[1] / DEG * s0.torque_constant_nm_per_a
        k_b0 /= s0.resistance_ohm
        x0 = np.log([s0.inertia_kgm2, s0.torque_constant_nm_per_a, k_a0,
                     s0.damping_above_nms, k_b0, s0.damping_below_nms])  # fmt: skip

        def residual(x: np.ndarray) -> np.ndarray:
            j, km, ka, da, kb, db = np.exp(x)
            out = []
            for g, (k, d) in zip(targets, ((ka, da), (kb, db)), strict=True):
                ratio = np.log(physical(j, km, k, d) / g)
                out.extend([ratio.real, ratio.imag])
            return np.concatenate(out)

        fit = scipy.optimize.least_squares(residual, x0, method="lm")
        j, km, ka, da, kb, db = np.exp(fit.x)
        span = 90.0
        to_v = span * DEG * resistance_ohm / km  # stiffness [N·m/rad] → rise over span [V]
        return InverseModel(
            inertia_kgm2=float(j),
            torque_constant_nm_per_a=float(km),
            resistance_ohm=resistance_ohm,
            inductance_h=inductance_h,
            damping_above_nms=float(da),
            damping_below_nms=float(db),
            friction_above_v=friction_above_v,
            friction_below_v=friction_below_v,
            overlap_half_deg=start.overlap_half_deg,
            rise_above_deg=rise_above[0] if rise_above else (0.0, span),
            rise_above_v=rise_above[1] if rise_above else (0.0, ka * to_v),
            rise_below_deg=rise_below[0] if rise_below else (0.0, span),
            rise_below_v=rise_below[1] if rise_below else (0.0, kb * to_v),
        )

    def pack(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(parameter vector, above offsets, above volts, below offsets, below volts)."""
        p = np.zeros(N_MODEL)
        p[M_J] = self.inertia_kgm2
        p[M_KM] = self.torque_constant_nm_per_a
        p[M_R] = self.resistance_ohm
        p[M_L] = self.inductance_h
        p[M_DU] = self.damping_above_nms
        p[M_DL] = self.damping_below_nms
        p[M_FU] = self.friction_above_v
        p[M_FL] = self.friction_below_v
        p[M_BAND] = self.overlap_half_deg
        p[M_V0] = self.friction_velocity_rad_s
        arr = [np.asarray(x, dtype=np.float64) for x in (
            self.rise_above_deg, self.rise_above_v, self.rise_below_deg, self.rise_below_v
        )]  # fmt: skip
        return p, arr[0], arr[1], arr[2], arr[3]


def trajectory_matrices(w_rad_s: float, h_s: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH transition of the critically damped 4th-order filter ``(w/(s+w))⁴``.

    States ``[θ, θ', θ'', θ''']``; returns ``(Φ (4, 4), Γ (4,))`` for the target as input.
    """
    w = float(w_rad_s)
    if not w > 0:
        raise ValueError(f"trajectory bandwidth must be positive, got {w}")
    a = np.array(
        [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [-(w**4), -4 * w**3, -6 * w**2, -4 * w]],
        dtype=float,
    )
    big = np.zeros((5, 5))
    big[:4, :4] = a * h_s
    big[3, 4] = w**4 * h_s
    e = scipy.linalg.expm(big)
    return e[:4, :4].copy(), e[:4, 4].copy()


def trajectory_bandwidth(
    step_deg: float, w_rad_s: float, reference_step_deg: float, exponent: float
) -> float:
    """Bandwidth for a step: ``w`` up to the reference step, falling as ``|Δ|^-exponent``."""
    size = max(abs(step_deg), 1e-9)
    return w_rad_s * min(1.0, (reference_step_deg / size) ** exponent)


@njit(cache=True, inline="always")
def _rise(off: float, xs: np.ndarray, ys: np.ndarray) -> tuple[float, float]:
    """Rise above the edge [V] and its slope [V/deg] at an offset ≥ 0 (extrapolated)."""
    n = xs.shape[0]
    k = 0
    while k < n - 2 and off >= xs[k + 1]:
        k += 1
    slope = (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k])
    return ys[k] + slope * (off - xs[k]), slope


@njit(cache=True)
def spring_voltage(
    off_deg: float,
    b_u: float,
    b_l: float,
    p: np.ndarray,
    ua: np.ndarray,
    uv: np.ndarray,
    la: np.ndarray,
    lv: np.ndarray,
) -> tuple[float, float, float]:
    """Static holding voltage at an offset from the dead-zone position.

    Returns (voltage [V], its slope [V/deg], the preload part [V]): the edge plus the
    spring's rise, falling linearly to zero inside the overlap band.
    """
    w = p[M_BAND]
    if off_deg >= w:
        r, s = _rise(off_deg, ua, uv)
        return b_u + r, s, b_u
    if off_deg <= -w:
        r, s = _rise(-off_deg, la, lv)
        return b_l - r, s, b_l
    if off_deg >= 0.0:
        r, _ = _rise(w, ua, uv)
        return (b_u + r) * off_deg / w, (b_u + r) / w, b_u * off_deg / w
    r, _ = _rise(w, la, lv)
    return (b_l - r) * (-off_deg) / w, -(b_l - r) / w, b_l * (-off_deg) / w


@njit(cache=True)
def feedforward(
    p_deg: float,
    v_deg_s: float,
    a_deg_s2: float,
    j_deg_s3: float,
    dz: float,
    b_u: float,
    b_l: float,
    p: np.ndarray,
    ua: np.ndarray,
    uv: np.ndarray,
    la: np.ndarray,
    lv: np.ndarray,
) -> tuple[float, float]:
    """Model-inverse voltage along the trajectory, and its preload part [V]."""
    om, al, je = v_deg_s * DEG, a_deg_s2 * DEG, j_deg_s3 * DEG
    i_d, slope, pre, d, fric, s = _demand(p_deg, om, al, dz, b_u, b_l, p, ua, uv, la, lv)
    km, r, v0 = p[M_KM], p[M_R], p[M_V0]
    ds = (1.0 - s * s) / v0 * al
    # the demand's rate; the spring's part: slope [V/deg] · θ' [deg/s] / R
    di_d = (p[M_J] * je + d * al) / km + (slope * v_deg_s + fric * ds) / r
    return p[M_L] * di_d + r * i_d + km * om, pre


@njit(cache=True, inline="always")
def _demand(
    p_deg: float,
    om: float,
    al: float,
    dz: float,
    b_u: float,
    b_l: float,
    p: np.ndarray,
    ua: np.ndarray,
    uv: np.ndarray,
    la: np.ndarray,
    lv: np.ndarray,
) -> tuple[float, float, float, float, float, float]:
    """Current demand [A] at a trajectory point (speed [rad/s], acceleration [rad/s²]),
    and what its rate needs: the spring's slope [V/deg], the preload part [V], the side's
    damping and friction, and the friction's smoothed sign."""
    vs, slope, pre = spring_voltage(p_deg - dz, b_u, b_l, p, ua, uv, la, lv)
    above = p_deg >= dz
    d = p[M_DU] if above else p[M_DL]
    fric = p[M_FU] if above else p[M_FL]
    s = math.tanh(om / p[M_V0])
    i_d = (p[M_J] * al + d * om) / p[M_KM] + (vs + fric * s) / p[M_R]
    return i_d, slope, pre, d, fric, s


@njit(cache=True)
def current_demand(
    p_deg: float,
    v_deg_s: float,
    a_deg_s2: float,
    dz: float,
    b_u: float,
    b_l: float,
    p: np.ndarray,
    ua: np.ndarray,
    uv: np.ndarray,
    la: np.ndarray,
    lv: np.ndarray,
) -> float:
    """Armature current that moves the ideal plate on the trajectory point [A]."""
    return _demand(p_deg, v_deg_s * DEG, a_deg_s2 * DEG, dz, b_u, b_l, p, ua, uv, la, lv)[0]


@njit(cache=True)
def feedforward_step(
    x0: np.ndarray,
    x1: np.ndarray,
    h_s: float,
    dz: float,
    b_u: float,
    b_l: float,
    p: np.ndarray,
    ua: np.ndarray,
    uv: np.ndarray,
    la: np.ndarray,
    lv: np.ndarray,
) -> float:
    """The sample's voltage that takes the armature current from the demand at the
    trajectory point ``x0`` to that at the next point ``x1`` (the armature's exact ZOH
    step with the back-EMF of the mean speed), so a fast change of the demand, as when
    the trajectory crosses the overlap band within a sample, is not lost between samples.
    """
    i0 = current_demand(x0[0], x0[1], x0[2], dz, b_u, b_l, p, ua, uv, la, lv)
    i1 = current_demand(x1[0], x1[1], x1[2], dz, b_u, b_l, p, ua, uv, la, lv)
    r = p[M_R]
    a = math.exp(-r * h_s / p[M_L])
    emf = p[M_KM] * 0.5 * (x0[1] + x1[1]) * DEG
    return r * (i1 - a * i0) / (1.0 - a) + emf


@njit(cache=True)
def knock_amplitude(w: int, h_s: float, p: np.ndarray, gain: float) -> float:
    """First knock's amplitude [V]: ``gain`` times the pulse that just brings the
    armature current to the static friction below the dead-zone from a plate held at the
    centre of its friction band (``w`` samples of ``+A`` raise the current by
    ``A (1 - e^(-w h R/L)) / R``)."""
    rise = 1.0 - math.exp(-w * h_s * p[M_R] / p[M_L])
    return gain * STATIC_PER_KINETIC * p[M_FL] / rise


@njit(cache=True)
def position_tick(
    y_deg: float,
    tcfg: np.ndarray,
    ts: np.ndarray,
    dz: float,
    b_u: float,
    b_l: float,
    mp: np.ndarray,
    ua: np.ndarray,
    uv: np.ndarray,
    la: np.ndarray,
    lv: np.ndarray,
    i_a: float,
) -> float:
    """One tick of impulsive positioning of a plate static friction holds off target.

    The plate is held at the centre of its friction band (the model's friction-free
    holding voltage at its angle), so it stays where it is; while the mean error over
    the last samples is beyond ``T_KNOCK_BAND``, a bipolar pulse (``+A`` for ``w``
    samples, then ``-A`` for ``w``, which takes the armature current back) knocks it
    toward the target, and the next knock waits until the plate has stopped and its
    position has been averaged. The amplitude learns from each knock's result (no
    motion: larger; past the target: smaller; short: a little larger) and is kept
    across steps, so the unit's own static friction sets it.

    ``i_a`` is the measured armature current [A], NaN when the law does not regulate
    it; when given, a hold brings the current to the holding value (:func:`_hold`).
    """
    w = int(tcfg[T_KNOCK_WIDTH])
    nw = int(tcfg[T_KNOCK_WAIT])
    vmax = tcfg[T_VMAX]
    seq = int(ts[TS_KSEQ])
    if seq > 0:
        a = _knock(ts, vmax) * ts[TS_KSIGN]
        v = ts[TS_KBASE] + (a if seq > w else -a)
        ts[TS_KSEQ] = seq - 1.0
        ts[TS_KCNT] = 0.0
        ts[TS_KSUM] = 0.0
        return v
    # the plate's mean error since it stopped (a few samples after the knock), over a
    # growing window: the longer it rests, the surer the estimate
    ts[TS_KCNT] += 1.0
    cnt = int(ts[TS_KCNT])
    if cnt > KNOCK_SETTLE:
        ts[TS_KSUM] += y_deg - ts[TS_TARGET]
    if cnt < KNOCK_SETTLE + nw:
        return _hold(ts, tcfg, mp, i_a)
    e = ts[TS_KSUM] / (cnt - KNOCK_SETTLE)
    e0 = ts[TS_KE0]
    band = tcfg[T_KNOCK_BAND]
    if e0 == e0:
        moved = (e - e0) * ts[TS_KSIGN]
        if moved < KNOCK_NO_MOTION_DEG:
            ts[TS_KAMP] = min(vmax, 1.2 * ts[TS_KAMP])
        elif abs(e) > band and e * e0 < 0.0:
            # past the target: the move grows steeply with the amplitude's excess over
            # the friction's threshold, so a moderate step back
            ts[TS_KAMP] *= 0.8 if moved > 2.0 * abs(e0) else 0.9
        elif abs(e) > band:
            ts[TS_KAMP] *= 1.05
        ts[TS_KE0] = math.nan
    # short of the target, a knock risks overshoot (a knock moves the plate 0.03-0.06°
    # and SPEC §2 allows 5 % of a 1.5° step): there the band is KNOCK_SHORT_BAND_DEG
    if e * ts[TS_DIR] < 0.0:
        band = max(band, tcfg[T_KNOCK_SHORT])
    if abs(e) <= band:
        return _hold(ts, tcfg, mp, i_a)
    ts[TS_KCNT] = 0.0
    ts[TS_KSUM] = 0.0
    # the plate moved a little: the holding voltage at its new angle
    ts[TS_KBASE], _, _ = spring_voltage(ts[TS_TARGET] + e - dz, b_u, b_l, mp, ua, uv, la, lv)
    ts[TS_KSIGN] = -1.0 if e > 0.0 else 1.0
    ts[TS_KE0] = e
    ts[TS_KSEQ] = 2.0 * w - 1.0
    return ts[TS_KBASE] + _knock(ts, vmax) * ts[TS_KSIGN]


@njit(cache=True, inline="always")
def _hold(ts: np.ndarray, tcfg: np.ndarray, mp: np.ndarray, i_a: float) -> float:
    """The holding voltage [V]; with the current measured (``i_a`` not NaN), the voltage
    that brings the armature current to the holding value in one sample. Positioning may
    take over from a loop that has just pumped the current (a -10 V spike broke
    spread:0:49 away at 8 deg, -40 C); at the holding voltage that excess decays with
    L/R (37 ms) and drove the plate 0.8 deg on."""
    if i_a != i_a:
        return ts[TS_KBASE]
    return _current_to(ts[TS_KBASE] / mp[M_R], i_a, tcfg, mp)


@njit(cache=True, inline="always")
def _current_to(i_set: float, i_now: float, tcfg: np.ndarray, mp: np.ndarray) -> float:
    """The voltage [V] that takes the armature current from ``i_now`` to ``i_set`` [A] in
    one sample (the current decays by ``T_ARM_DECAY`` per sample at standstill), within
    the motor's limit."""
    a_rl = tcfg[T_ARM_DECAY]
    v = mp[M_R] * (i_set - a_rl * i_now) / (1.0 - a_rl)
    return min(tcfg[T_VMAX], max(-tcfg[T_VMAX], v))


@njit(cache=True, inline="always")
def _track_current(ts: np.ndarray, tcfg: np.ndarray, v: float, om: float, mp: np.ndarray) -> None:
    """The armature's model current after a sample of ``v`` at speed ``om`` [rad/s] (what
    a crossing stop goes by when the current is not measured)."""
    if tcfg[T_XBAND] > 0.0:
        a = tcfg[T_ARM_DECAY]
        ts[TS_IM] = a * ts[TS_IM] + (1.0 - a) * (v - mp[M_KM] * om) / mp[M_R]


@njit(cache=True, inline="always")
def _knock(ts: np.ndarray, vmax: float) -> float:
    """The knock's amplitude [V], limited so that neither polarity saturates (a clipped
    half would leave a net current impulse, and push the plate the wrong way)."""
    return max(0.0, min(ts[TS_KAMP], vmax - abs(ts[TS_KBASE])))


@njit(cache=True)
def tick_trajectory(
    y_deg: float,
    i_meas_a: float,
    adapting: bool,
    law_cfg: np.ndarray,
    tcfg: np.ndarray,
    phi_t: np.ndarray,
    gam_t: np.ndarray,
    phi_t2: np.ndarray,
    gam_t2: np.ndarray,
    mp: np.ndarray,
    ua: np.ndarray,
    uv: np.ndarray,
    la: np.ndarray,
    lv: np.ndarray,
    phi: np.ndarray,
    gam: np.ndarray,
    co: np.ndarray,
    ll: np.ndarray,
    kk: np.ndarray,
    kkc: np.ndarray,
    phic: np.ndarray,
    xh: np.ndarray,
    xi: np.ndarray,
    ts: np.ndarray,
    ebuf: np.ndarray,
    vbuf: np.ndarray,
    pair: np.ndarray,
    st: np.ndarray,
) -> float:
    """One tick of the trajectory-tracking law: measured angle in, motor voltage out.

    ``ts`` holds the trajectory state and the target; the region designs' arrays are
    those of :mod:`core.control.kernel` (row 0 of ``xh`` and ``xi[0]`` are the shared
    observer and integrator, rows 2 and 3 are scratch; ``kkc`` holds the observer gains
    for [angle, current] when the current is measured).
    """
    m = phi.shape[1]
    n = m - 1
    h = tcfg[T_H]
    r = ts[TS_TARGET]
    dz, b_u, b_l = law_cfg[C_DZPOS], law_cfg[C_B_U], law_cfg[C_B_L]
    nb = ebuf.shape[0]
    k = int(ts[TS_K])
    ebuf[k % nb] = y_deg - r
    ts[TS_K] = k + 1.0
    done = abs(r - ts[TS_P]) < 1e-3 and abs(ts[TS_V]) < 0.5
    mean_e = 0.0
    lo = 1e9
    hi = -1e9
    for q in range(nb):
        mean_e += ebuf[q]
        lo = min(lo, ebuf[q])
        hi = max(hi, ebuf[q])
    mean_e /= nb
    # while an estimator adapts: no hold (a plate held in static friction tells the
    # disturbance observer about friction, not about the edges; it biased b_l by 6 %),
    # nor the measured current (the estimators read the edges from the voltage the
    # angle-only observer's ripple works against friction with)
    kband = 0.0 if adapting else tcfg[T_KNOCK_BAND]
    band = 0.0 if adapting or kband > 0.0 else tcfg[T_HOLD_BAND]
    quiet = tcfg[T_CURRENT] != 0.0 and not adapting
    # impulsive positioning below the dead-zone, once the trajectory has (nearly) arrived
    # and the plate has stopped (the newer and older halves of its last samples agree)
    if ts[TS_KMODE] != 0.0:
        if kband == 0.0 or abs(mean_e) > KNOCK_RELEASE_DEG:
            ts[TS_KMODE] = 0.0
    elif (
        kband > 0.0
        and k >= 2 * KNOCK_STILL
        and r < dz - KNOCK_DZ_MARGIN_DEG
        and abs(r - ts[TS_P]) < KNOCK_NEAR_DEG
        and abs(ts[TS_V]) < KNOCK_NEAR_DEG_S
    ):
        half = KNOCK_STILL
        old_half = 0.0
        new_half = 0.0
        lo2 = 1e9
        hi2 = -1e9
        for q in range(half):
            a_new = ebuf[(k - q) % nb]
            a_old = ebuf[(k - half - q) % nb]
            new_half += a_new
            old_half += a_old
            lo2 = min(lo2, a_new, a_old)
            hi2 = max(hi2, a_new, a_old)
        if (
            abs(new_half - old_half) / half < KNOCK_STILL_DEG
            and hi2 - lo2 < 0.12
            and abs(new_half / half) < KNOCK_RELEASE_DEG
        ):
            ts[TS_KMODE] = 1.0
            ts[TS_KSEQ] = 0.0
            # the window's newer half is the first estimate of where it rests
            ts[TS_KCNT] = KNOCK_SETTLE + half
            ts[TS_KSUM] = new_half
            ts[TS_KE0] = math.nan
            if ts[TS_KAMP] == 0.0:
                ts[TS_KAMP] = knock_amplitude(
                    int(tcfg[T_KNOCK_WIDTH]), tcfg[T_H], mp, tcfg[T_KNOCK_GAIN]
                )
            ts[TS_KBASE], _, _ = spring_voltage(
                r + new_half / half - dz, b_u, b_l, mp, ua, uv, la, lv
            )
    if ts[TS_HELD] != 0.0:
        if not done or abs(mean_e) > tcfg[T_HOLD_RELEASE]:
            ts[TS_HELD] = 0.0
    elif (
        band > 0.0
        and done
        and k >= nb
        and abs(mean_e) < band
        and hi - lo < 3.0 * band
        and (tcfg[T_HOLD_BELOW] == 0.0 or r < dz - 1.0)
    ):
        ts[TS_HELD] = 1.0
    # the trajectory's present point
    p_d, v_d, a_d, j_d = ts[TS_P], ts[TS_V], ts[TS_A], ts[TS_J]
    # advance the trajectory for the next tick (in place, exact ZOH); after a crossing
    # the plan starts again from rest, at the bandwidth of what remains of the step
    if ts[TS_XDONE] != 0.0:
        phi_t = phi_t2
        gam_t = gam_t2
    nxt0 = phi_t[0, 0] * p_d + phi_t[0, 1] * v_d + phi_t[0, 2] * a_d + phi_t[0, 3] * j_d
    nxt1 = phi_t[1, 0] * p_d + phi_t[1, 1] * v_d + phi_t[1, 2] * a_d + phi_t[1, 3] * j_d
    nxt2 = phi_t[2, 0] * p_d + phi_t[2, 1] * v_d + phi_t[2, 2] * a_d + phi_t[2, 3] * j_d
    nxt3 = phi_t[3, 0] * p_d + phi_t[3, 1] * v_d + phi_t[3, 2] * a_d + phi_t[3, 3] * j_d
    ts[TS_P] = nxt0 + gam_t[0] * r
    ts[TS_V] = nxt1 + gam_t[1] * r
    ts[TS_A] = nxt2 + gam_t[2] * r
    ts[TS_J] = nxt3 + gam_t[3] * r
    xw = tcfg[T_XBAND]
    if xw > 0.0 and not adapting:
        dirn = 1.0 if r > dz else -1.0
        i_now = i_meas_a if i_meas_a == i_meas_a else ts[TS_IM]
        if (
            ts[TS_XMODE] == 0.0
            and ts[TS_XDONE] == 0.0
            and dirn * (r - dz) > xw
            and dirn * (ts[TS_P] - dz) > -xw
            and dirn * (p_d - dz) < xw
        ):
            # the plan reaches the band on its way to a target beyond it: the plate
            # stops there, against the far spring's preload, until the armature current
            # has flipped (L ΔI / V: about 6 ms), so the plan stops too
            ts[TS_XMODE] = 1.0
            ts[TS_XCNT] = 0.0
            ts[TS_XIFAR] = (b_u if dirn > 0.0 else b_l) / mp[M_R]
            ts[TS_XRAMP] = i_now if dirn * (r - dz) < xw + CROSS_SHORT_DEG else math.nan
        if ts[TS_XMODE] != 0.0:
            ts[TS_XCNT] += 1.0
            ifar = ts[TS_XIFAR]
            i_set = ifar
            if ts[TS_XRAMP] == ts[TS_XRAMP]:
                # a target close beyond the band: inside it the plate goes where the
                # current puts it, and a flip at full voltage threw it out of the band
                # at 110 deg/s, 0.3 deg past the target (spread:0:163, 19.5 -> 16)
                ts[TS_XRAMP] += dirn * CROSS_RAMP_A_MS * h * 1e3
                if dirn * (ts[TS_XRAMP] - ifar) < 0.0:
                    i_set = ts[TS_XRAMP]
            ts[TS_P], ts[TS_V], ts[TS_A], ts[TS_J] = p_d, 0.0, 0.0, 0.0
            for q in range(phi.shape[1]):
                xh[0, q] = 0.0
            if dirn * (i_now - ifar) >= -CROSS_DONE_A or ts[TS_XCNT] > CROSS_MAX:
                # flipped: the plan starts again from rest where the plate is
                ts[TS_XMODE] = 0.0
                ts[TS_XDONE] = 1.0
                ts[TS_P] = dz + dirn * max(xw, dirn * (y_deg - dz))
            v = _current_to(i_set, i_now, tcfg, mp)
            _track_current(ts, tcfg, v, 0.0, mp)
            st[S_V] = v
            st[S_REGION] = 0 if dirn > 0.0 else 1
            return v
    if ts[TS_HELD] != 0.0:
        st[S_V] = ts[TS_VHOLD]
        _track_current(ts, tcfg, ts[TS_VHOLD], 0.0, mp)
        return ts[TS_VHOLD]
    if ts[TS_KMODE] != 0.0:
        v = position_tick(
            y_deg, tcfg, ts, dz, b_u, b_l, mp, ua, uv, la, lv, i_meas_a if quiet else math.nan
        )
        st[S_V] = v
        _track_current(ts, tcfg, v, 0.0, mp)
        return v
    vmax = tcfg[T_VMAX]
    if tcfg[T_DISCRETE] != 0.0:
        pair[0, 0], pair[0, 1], pair[0, 2] = p_d, v_d, a_d
        pair[1, 0], pair[1, 1], pair[1, 2] = ts[TS_P], ts[TS_V], ts[TS_A]
        vff = feedforward_step(pair[0], pair[1], h, dz, b_u, b_l, mp, ua, uv, la, lv)
    else:
        vff, _ = feedforward(p_d, v_d, a_d, j_d, dz, b_u, b_l, mp, ua, uv, la, lv)
    vff_raw = vff
    vff = min(vmax, max(-vmax, vff))
    j = 0 if p_d >= dz else 1
    # a plate static friction holds off target below the dead-zone is moved by the
    # angle-only observer, whose noise-driven ripple works the friction like a dither
    stuck_off = done and k >= nb and r < dz - 1.0 and abs(mean_e) > tcfg[T_DITHER_BAND]
    use_i = quiet and i_meas_a == i_meas_a and not stuck_off
    u_fb = -ll[j, n] * xi[0] - xh[0, n]
    for q in range(n):
        u_fb -= ll[j, q] * xh[0, q]
    if use_i and tcfg[T_TORQUE] != 0.0:
        # a torque disturbance is cancelled by a standing current, not only a voltage:
        # regulate the current's deviation to that (-d/R) instead of to zero
        u_fb -= ll[j, 2] * xh[0, n] / mp[M_R]
    v = min(vmax, max(-vmax, vff + u_fb))
    u_a = v - vff
    # integrate the tracking error, unless that pushes further into saturation
    ey = y_deg - p_d
    li = ll[j, n]
    if not (u_a != u_fb and (u_fb - u_a) * (-li) * (-ey) > 0.0):
        xi[0] += h * (-ey)
    innov = ey
    for q in range(m):
        innov -= co[j, q] * xh[0, q]
    if use_i:
        # the measured armature current's deviation from the trajectory's demand is the
        # observer's second output (state 2 of the physical basis), with its own gains
        i_d = _demand(p_d, v_d * DEG, a_d * DEG, dz, b_u, b_l, mp, ua, uv, la, lv)[0]
        innov_i = i_meas_a - i_d - xh[0, 2]
        for q in range(m):
            xh[3, q] = kkc[j, 0, q] * innov + kkc[j, 1, q] * innov_i
    else:
        for q in range(m):
            xh[3, q] = kk[j, q] * innov
    u_obs = v - vff_raw if quiet and tcfg[T_OBS_RAW] != 0.0 else u_a
    ph = phic if use_i else phi
    for q in range(m):
        acc = gam[j, q] * u_obs + xh[3, q]
        for s in range(m):
            acc += ph[j, q, s] * xh[0, s]
        xh[2, q] = acc
    for q in range(m):
        xh[0, q] = xh[2, q]
    vbuf[k % nb] = v
    total = 0.0
    for q in range(nb):
        total += vbuf[q]
    ts[TS_VHOLD] = total / nb
    # the dead-zone compensation this voltage holds, as an estimator sees it: the edge
    # at the measured angle (the thesis' u = u_d + b)
    _, _, comp = spring_voltage(y_deg - dz, b_u, b_l, mp, ua, uv, la, lv)
    ts[TS_COMP] = comp
    ts[TS_FF] = vff
    _track_current(ts, tcfg, v, v_d * DEG, mp)
    st[S_V] = v
    st[S_REGION] = j
    st[S_UD] = v - comp
    st[S_COMP] = comp
    return v
