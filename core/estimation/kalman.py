"""Dead-zone adaptation from Kalman disturbance observers (thesis §9.4–9.5, eqs. 9.14–9.16).

Two observers (eq. 9.12), one per side of the dead-zone, equally fast in their
disturbance state, run every tick on the angle relative to the estimated dead-zone
position. Three update laws:

``"9.15"`` / ``"9.16"`` — observers fed with the compensated voltage ``v``. The extended
state ``x_e`` then tracks the whole spring torque: at rest on one side ``x_e = −b`` (eq.
5.1 with the model's static gain), so the edge of the side the plate is on moves
towards ``−x_e`` by a bounded step per sample (as printed, ``b + k(b − x_e)`` diverges;
the sign that converges is used). The dead-zone position is the angle at which ``x_e``
changes sign, averaged over the last ``n_crossings`` crossings taken half upwards and
half downwards (the observers' lag cancels). The observer watched is the one of the
side the plate comes from, with a Schmitt trigger (see the kernel); a crossing counts
once the plate has arrived at the other side. ``"9.16"`` takes the angle
``delay_samples`` before the sign change (delay compensation).

``"9.14"`` — observers fed with the linear controller's output ``u_d = v − comp``: ``x_e``
is the compensation error ``b̂ − b``; on a side the edge steps by ``−k x_e``, around the
estimated position (``|y| < side_margin``) the position steps by ``+k_dz x_e``.

The static gain must be the unit's. At rest ``x_e = y/G(1) − v``; with the unit's map
``v = b + y/K`` that is ``−b + y (1/G(1) − 1/K)``, so a model gain ``G(1) ≠ K`` biases
the edge by ``y (1/K − 1/G(1))`` at the rest angle ``y``. The thesis' models have the
nominal gain; a spread unit's differs by up to ±20 % (spread:0:1 below: 17.3 against
13.4 °/V, −6 % on ``b_l`` at any temperature, since R(T) scales both alike). So on its
first tick the estimator takes each side's static gain from the control law's own
models (:meth:`KalmanDeadZoneEstimator.adopt_static_gains`). The 9.15/9.16 edge updates
also wait ``settle_samples`` after the plate enters a side (the entry transient's
``x_e`` is 10–30 % off) and their gain falls with support (``gain_halving_samples``,
floor ``min_edge_gain``): the tuned controller chatters at rest and one rest's ``x_e``
is a few per cent off, so the estimate averages over several rests.

Safeguards: no edge update while the voltage is saturated (the supply's current limit
makes the model wrong; crossings still count, see the kernel), nothing while the
estimator is told of a fault; each step is bounded; every estimate carries a confidence in [0, 1].

The per-tick work is one numba-compiled kernel (:func:`kalman_tick`) on preallocated
arrays; it allocates nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit

from core.control.law import DeadZone
from core.design import (
    THESIS_MODELS,
    THESIS_WEIGHTS,
    DiscreteModel,
    kalman_predictor_gain,
    make_model,
)
from core.design.lqg import ObserverWeights, disturbance_extended
from core.estimation.models import SIDE_NAMES, Confidence, steady_state_per_volt

LAWS = ("9.14", "9.15", "9.16")
#: the update law as the kernel reads it (``P_LAW``): 9.14 adapts from the linear
#: controller's output, 9.15 and 9.16 from the compensated voltage (9.16 with the
#: crossing's angle taken ``delay_samples`` back)
LAW_9_14, LAW_9_15, LAW_9_16 = 0, 1, 2
LAW_CODES = {"9.14": LAW_9_14, "9.15": LAW_9_15, "9.16": LAW_9_16}

# parameter vector
P_GAIN, P_MAXSTEP, P_MARGIN, P_DELAY, P_VLIM, P_DZMIN, P_DZMAX = 0, 1, 2, 3, 4, 5, 6
P_LAW, P_NHALF, P_DZGAIN, P_DZMAXSTEP = 7, 8, 9, 10
P_SETTLE, P_GAIN_HALF, P_GAIN_MIN = 11, 12, 13
P_RECOVER, P_RECOVER_STEP = 14, 15
N_P = 16
# state vector
S_BU, S_BL, S_DZ, S_ARMED, S_HIST_K, S_UP_N, S_UP_K, S_DN_N, S_DN_K = range(9)
S_NU, S_NL, S_NDZ, S_TICKS, S_CAND, S_PEND_DIR, S_PREV_SIGN = 9, 10, 11, 12, 13, 14, 15
S_SIDE, S_SIDE_N, S_PEND_POS = 16, 17, 18
# position recovery: coarse crossings, independent of the position estimate
S_RC_DIR, S_RC_POS, S_RC_UP, S_RC_DN, S_RC_NUP, S_RC_NDN, S_RC_SA, S_RC_SB = range(19, 27)
# the swing's coarse crossings: direction (0: none yet), count and positions; the count
# and positions of a swing that ended before the other direction had any
S_RC_SWING_DIR, S_RC_SWING_N = 27, 28
S_RC_SWING_C = 29  # RECOVER_CANDIDATES slots
S_RC_PREV_N = 33
S_RC_PREV_C = 34  # RECOVER_CANDIDATES slots
# the edges as they were given, before any update made around a wrong position
S_BU_GIVEN, S_BL_GIVEN = 38, 39
N_S = 40
#: samples over which the plate's motion at a sign change is taken (position recovery)
RECOVER_SPAN = 4
#: samples back to where a coarse crossing must have come from (< HIST)
RECOVER_LOOKBACK = 60
#: coarse crossings averaged per direction (a running mean over about this many)
RECOVER_MEAN = 4.0
#: coarse crossings kept per swing (later ones in the same swing are not)
RECOVER_CANDIDATES = 4
HIST = 64


class _Law(Protocol):
    @property
    def compensation_v(self) -> float: ...


@dataclass(frozen=True)
class KalmanAdaptationConfig:
    """Gains and bounds of the adaptation law.

    Attributes
    ----------
    law : "9.14", "9.15" or "9.16"
    edge_gain : fraction of the edge error taken per sample (9.15/9.16) or ``k`` [1] (9.14)
    max_edge_step_v : bound on one sample's edge change [V]
    side_margin_deg : edges update only this far from the estimated position [deg]
    n_crossings : dead-zone crossings averaged (half up, half down)
    delay_samples : delay compensation of eq. 9.16 [samples]
    voltage_limit_v : no update at or beyond this |v| [V]
    min_dzpos_deg, max_dzpos_deg : bounds of the position estimate [deg]
    dz_gain_deg_per_v : ``k`` of the 9.14 position update [deg/V per sample]
    max_dz_step_deg : bound on one sample's position change in 9.14 [deg]
    settle_samples : 9.15/9.16: the edge of a side does not move for this many samples
        after the plate enters that side (the entry transient's ``x_e`` is not the edge)
    gain_halving_samples : 9.15/9.16: the edge gain is ``edge_gain / (1 + n / this)``
        after ``n`` updates of that edge, so the estimate averages over more rests as it
        gains support (the tuned controller chatters at rest, and one rest's ``x_e`` is
        a few per cent off the edge)…
    min_edge_gain : … but never below this, so it keeps tracking drift (temperature)
    recover_position : 9.15/9.16: recover from a position estimate off by more than
        ``side_margin_deg`` (off, the kernel behaves exactly as without it). The sides,
        windows and arrivals of the crossing logic are all taken relative to the
        estimate, so with it that far off no crossing is ever seen and the edges are fed
        biased rests. The observers' ``x_e`` change sign where the plate really crosses
        (a position error ``δ`` only shifts them by ``δ/G(1)``), so a coarse detector
        that needs no estimate runs beside: the upper ``x_e`` turning positive while the
        plate moves down faster than ``recover_speed_deg_per_s`` (a drive's burst at the
        start of a step comes with the plate at rest), having come from more than a
        margin above 60 ms before (a swing back from an overshoot does not), or the
        lower one turning negative likewise upwards, is a coarse crossing once the plate
        is two margins past it (or half a margin with that ``x_e`` past half the other
        edge, as the fine trigger confirms). The observer of the side the plate left
        also changes sign where the law brakes or its compensation switches sides at the
        wrong estimate, so a swing may hold several such crossings; the plate's is the
        one nearest the other direction's (see ``_end_swing``). With coarse crossings
        of both directions, a mean more than ``side_margin_deg`` from the estimate
        replaces it; the fine crossings and the edges' support start again, and the
        edges return to the given ones (updates made around the wrong position are
        biased by its error over the static gain).
    recover_speed_deg_per_s : see ``recover_position``
    follow_law_resistance : with ``static_gain_from_law``, take the static gains again
        at the law's running armature resistance whenever its ``resistance_ratio``
        changes (the unit's gain in deg/V falls as R rises). For a law that follows R
        from this estimator's own edges
        (:attr:`~core.control.law.LawConfig.track_resistance_from_edges`): with the
        commissioned gain kept, the edges a rest far from limp-home gives drift by
        ``y (1/K − 1/G(1))`` (8–10 % on ``b_l`` at 120 °C), and their ratio with them
    """

    law: str = "9.16"
    edge_gain: float = 0.002
    max_edge_step_v: float = 0.002
    side_margin_deg: float = 1.5
    n_crossings: int = 8
    delay_samples: int = 2
    voltage_limit_v: float = 12.0
    min_dzpos_deg: float = 0.0
    max_dzpos_deg: float = 40.0
    dz_gain_deg_per_v: float = 0.002
    max_dz_step_deg: float = 0.005
    settle_samples: int = 50
    gain_halving_samples: float = 1000.0
    min_edge_gain: float = 0.0005
    recover_position: bool = False
    recover_speed_deg_per_s: float = 75.0
    follow_law_resistance: bool = False

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ValueError(f"law={self.law!r}: use one of {', '.join(LAWS)}")
        if not 0 < self.edge_gain <= 1:
            raise ValueError(f"edge_gain must be in (0, 1], got {self.edge_gain}")
        if self.n_crossings < 2:
            raise ValueError(f"n_crossings must be >= 2, got {self.n_crossings}")
        if self.settle_samples < 0:
            raise ValueError(f"settle_samples must be >= 0, got {self.settle_samples}")
        if not self.gain_halving_samples > 0:
            raise ValueError(
                f"gain_halving_samples must be positive, got {self.gain_halving_samples}"
            )
        if not 0 < self.min_edge_gain <= self.edge_gain:
            raise ValueError(
                f"min_edge_gain must be in (0, edge_gain={self.edge_gain}], "
                f"got {self.min_edge_gain}"
            )
        if not self.recover_speed_deg_per_s > 0:
            raise ValueError(
                f"recover_speed_deg_per_s must be positive, got {self.recover_speed_deg_per_s}"
            )
        if not 0 <= self.delay_samples < HIST - 1:
            raise ValueError(f"delay_samples must be in [0, {HIST - 2}], got {self.delay_samples}")


@njit(cache=True)
def _observe(j: int, y: float, u: float, phi: np.ndarray, vec: np.ndarray, x: np.ndarray) -> float:
    """x ← Φ x + Γ u + K (y − C x) for observer j in place; returns its x_e."""
    m = phi.shape[1]
    e = y
    for q in range(m):
        e -= vec[j, 1, q] * x[j, q]
    for k in range(m):
        acc = vec[j, 0, k] * u + vec[j, 2, k] * e
        for q in range(m):
            acc += phi[j, k, q] * x[j, q]
        x[2, k] = acc
    for k in range(m):
        x[j, k] = x[2, k]
    return x[j, m - 1]


@njit(cache=True)
def _clip(a: float, lim: float) -> float:
    if a > lim:
        return lim
    if a < -lim:
        return -lim
    return a


@njit(cache=True)
def _record_crossing(down: bool, pos: float, p: np.ndarray, s: np.ndarray, buf: np.ndarray) -> bool:
    """Put a crossing's angle in its ring; the position is the mean of the up and the
    down crossings' means once both have one. True when the position changed."""
    nh = int(p[P_NHALF])
    if down:
        base, kk, nn = HIST + nh, S_DN_K, S_DN_N
    else:
        base, kk, nn = HIST, S_UP_K, S_UP_N
    i = int(s[kk])
    buf[base + i] = pos
    s[kk] = (i + 1) % nh
    s[nn] = min(float(nh), s[nn] + 1.0)
    s[S_NDZ] += 1.0
    n_up, n_dn = int(s[S_UP_N]), int(s[S_DN_N])
    if n_up == 0 or n_dn == 0:
        return False
    m_up = 0.0
    for q in range(n_up):
        m_up += buf[HIST + q]
    m_dn = 0.0
    for q in range(n_dn):
        m_dn += buf[HIST + nh + q]
    est = 0.5 * (m_up / n_up + m_dn / n_dn)
    s[S_DZ] = min(p[P_DZMAX], max(p[P_DZMIN], est))
    return True


@njit(cache=True)
def _enter_crossing(direction: float, at: float, s: np.ndarray) -> None:
    """One crossing into the running mean of its direction (1: down, -1: up)."""
    if direction > 0.0:
        s[S_RC_NDN] += 1.0
        s[S_RC_DN] += (at - s[S_RC_DN]) / min(s[S_RC_NDN], RECOVER_MEAN)
    else:
        s[S_RC_NUP] += 1.0
        s[S_RC_UP] += (at - s[S_RC_UP]) / min(s[S_RC_NUP], RECOVER_MEAN)


@njit(cache=True)
def _nearest(s: np.ndarray, first: int, n: int, to: float) -> float:
    """Of the ``n`` positions from ``s[first]`` the one nearest ``to``."""
    best = s[first]
    for i in range(1, n):
        if abs(s[first + i] - to) < abs(best - to):
            best = s[first + i]
    return best


@njit(cache=True)
def _end_swing(s: np.ndarray) -> None:
    """Enter the crossing of the swing that ended (its direction ``S_RC_SWING_DIR``).

    The plate crosses limp-home once per swing, and the up and down crossings meet
    there; the observer of the side the plate left also changes sign where the law's
    compensation switches sides or the plate brakes. So of a swing's crossings the one
    nearest the other direction's crossings is the plate's: nearest their mean once
    there is one, else (the first swings) the closest pair of this and the swing before.
    """
    direction = s[S_RC_SWING_DIR]
    n = int(s[S_RC_SWING_N])
    other = s[S_RC_NUP] if direction > 0.0 else s[S_RC_NDN]
    if other > 0.0:
        mean = s[S_RC_UP] if direction > 0.0 else s[S_RC_DN]
        _enter_crossing(direction, _nearest(s, S_RC_SWING_C, n, mean), s)
        return
    m = int(s[S_RC_PREV_N])
    if m == 0:  # the first swing: keep its crossings for the next one
        for i in range(n):
            s[S_RC_PREV_C + i] = s[S_RC_SWING_C + i]
        s[S_RC_PREV_N] = n
        return
    gap, a, b = np.inf, 0.0, 0.0
    for i in range(m):
        c = _nearest(s, S_RC_SWING_C, n, s[S_RC_PREV_C + i])
        if abs(c - s[S_RC_PREV_C + i]) < gap:
            gap, a, b = abs(c - s[S_RC_PREV_C + i]), s[S_RC_PREV_C + i], c
    _enter_crossing(-direction, a, s)
    _enter_crossing(direction, b, s)
    s[S_RC_PREV_N] = 0.0


@njit(cache=True)
def _swing_ended(direction: float, s: np.ndarray) -> bool:
    """Take a confirmed coarse crossing (``direction`` 1: down, -1: up at ``S_RC_POS``)
    into its swing; True when it began a new swing, so the one before was entered."""
    if s[S_RC_SWING_DIR] == direction:
        n = int(s[S_RC_SWING_N])
        if n < RECOVER_CANDIDATES:
            s[S_RC_SWING_C + n] = s[S_RC_POS]
            s[S_RC_SWING_N] = n + 1
        return False
    ended = s[S_RC_SWING_DIR] != 0.0
    if ended:
        _end_swing(s)
    s[S_RC_SWING_DIR] = direction
    s[S_RC_SWING_C] = s[S_RC_POS]
    s[S_RC_SWING_N] = 1.0
    return ended


@njit(cache=True)
def _recover(
    angle_deg: float, xa: float, xb: float, hk: int, p: np.ndarray, s: np.ndarray, buf: np.ndarray
) -> bool:
    """Coarse crossings that need no position estimate (see ``recover_position``); True
    when they moved the estimate."""
    d = int(p[P_DELAY]) if int(p[P_LAW]) == LAW_9_16 else 0
    pos = buf[(hk - d + HIST) % HIST]
    vel = buf[hk] - buf[(hk - RECOVER_SPAN + HIST) % HIST]
    step = p[P_RECOVER_STEP]
    sa = 1.0 if xa > 0.0 else 0.0
    sb = 1.0 if xb > 0.0 else 0.0
    # where the plate was RECOVER_LOOKBACK samples before: a crossing comes from more
    # than a margin away (a swing back from an overshoot at a rest does not)
    origin = buf[(hk - RECOVER_LOOKBACK + HIST) % HIST]
    margin = p[P_MARGIN]
    if sa == 1.0 and s[S_RC_SA] == 0.0 and vel < -step and origin - pos > margin:
        s[S_RC_DIR] = 1.0  # coming down
        s[S_RC_POS] = pos
    elif sb == 0.0 and s[S_RC_SB] == 1.0 and vel > step and pos - origin > margin:
        s[S_RC_DIR] = -1.0  # coming up
        s[S_RC_POS] = pos
    s[S_RC_SA] = sa
    s[S_RC_SB] = sb
    direction = s[S_RC_DIR]
    if direction == 0.0:
        return False
    past = direction * (s[S_RC_POS] - angle_deg)  # > 0: travelled on in the direction
    if past < -margin:  # went back: a swing, not a crossing
        s[S_RC_DIR] = 0.0
        return False
    # confirmed two margins on, or half a margin on with the watched x_e past half the
    # other side's edge (the plate may come to rest close beyond the crossing)
    xw = xa if direction > 0.0 else -xb
    thr = 0.5 * (-s[S_BL] if direction > 0.0 else s[S_BU])
    if past < 2.0 * margin and not (past >= 0.5 * margin and xw > thr):
        return False
    s[S_RC_DIR] = 0.0
    if not _swing_ended(direction, s):
        return False
    if s[S_RC_NUP] == 0.0 or s[S_RC_NDN] == 0.0:
        return False
    coarse = 0.5 * (s[S_RC_UP] + s[S_RC_DN])
    if abs(coarse - s[S_DZ]) <= margin:
        return False
    s[S_DZ] = min(p[P_DZMAX], max(p[P_DZMIN], coarse))
    # start the fine crossings and the edges' support again around the new estimate
    s[S_UP_N] = 0.0
    s[S_DN_N] = 0.0
    s[S_UP_K] = 0.0
    s[S_DN_K] = 0.0
    s[S_ARMED] = 0.0
    s[S_PREV_SIGN] = 0.0
    s[S_PEND_DIR] = 0.0
    s[S_NU] = 0.0
    s[S_NL] = 0.0
    s[S_BU] = s[S_BU_GIVEN]
    s[S_BL] = s[S_BL_GIVEN]
    return True


@njit(cache=True)
def kalman_tick(
    angle_deg: float,
    v: float,
    u_d: float,
    fault: bool,
    p: np.ndarray,
    phi: np.ndarray,
    vec: np.ndarray,
    x: np.ndarray,
    s: np.ndarray,
    buf: np.ndarray,
) -> bool:
    """One tick of both observers and the update law; True when an estimate changed.

    Parameters
    ----------
    angle_deg : measured angle [deg]; v : applied (compensated) voltage [V];
    u_d : linear controller output [V] (9.14's input)
    p : parameters (``P_*``); phi : (2, m, m) extended Φ per side (0 above, 1 below);
    vec : (2, 3, m) rows Γ, C, K per side; x : (3, m) observer states and a scratch row;
    s : state (``S_*``); buf : angle history (HIST) then up and down crossing rings
    """
    law = int(p[P_LAW])
    dz = s[S_DZ]
    y = angle_deg - dz
    u = u_d if law == LAW_9_14 else v
    xa = _observe(0, y, u, phi, vec, x)
    xb = _observe(1, y, u, phi, vec, x)
    hk = int(s[S_HIST_K])
    buf[hk] = angle_deg
    s[S_HIST_K] = (hk + 1) % HIST
    s[S_TICKS] += 1.0
    if fault:
        return False
    # while saturated (current-limited) the edges do not move; the crossing timing
    # still counts: up and down crossings saturate alike and their lags cancel
    free = abs(v) < p[P_VLIM] - 1e-9
    if law == LAW_9_14:
        return _update_9_14(y, dz, xa, xb, free, p, s)
    changed = False
    if p[P_RECOVER] != 0.0 and _recover(angle_deg, xa, xb, hk, p, s, buf):
        dz = s[S_DZ]
        y = angle_deg - dz
        changed = True
    _watch_crossing(xa, xb, hk, dz, law, p, s, buf)
    changed = _arrive(y, p, s, buf) or changed
    return _update_edges(y, xa, xb, free, p, s) or changed


@njit(cache=True)
def _update_9_14(
    y: float, dz: float, xa: float, xb: float, free: bool, p: np.ndarray, s: np.ndarray
) -> bool:
    """Eq. 9.14: beyond the margin each side's edge steps against its observer's
    disturbance estimate; within it, the position does."""
    if not free:
        return False
    margin = p[P_MARGIN]
    gain = p[P_GAIN]
    lim = p[P_MAXSTEP]
    if y > margin:
        s[S_BU] = max(1e-3, s[S_BU] - _clip(gain * xa, lim))
        s[S_NU] += 1.0
    elif y < -margin:
        s[S_BL] = min(-1e-3, s[S_BL] - _clip(gain * xb, lim))
        s[S_NL] += 1.0
    else:
        xe = xa if y >= 0.0 else xb
        step = _clip(p[P_DZGAIN] * xe, p[P_DZMAXSTEP])
        s[S_DZ] = min(p[P_DZMAX], max(p[P_DZMIN], dz + step))
        s[S_NDZ] += 1.0
    return True


@njit(cache=True)
def _watch_crossing(
    xa: float,
    xb: float,
    hk: int,
    dz: float,
    law: int,
    p: np.ndarray,
    s: np.ndarray,
    buf: np.ndarray,
) -> None:
    """The crossing trigger of 9.15/9.16 (armed by a side, :func:`_update_edges`).

    Coming down from above the upper observer's x_e (−b_u < 0) turns positive; coming up
    from below the lower observer's x_e (−b_l > 0) turns negative. A Schmitt trigger: the
    crossing is the angle at the watched x_e's last change of sign before it passes half
    the other side's edge with the new sign (the angle of the change of sign, which must
    happen within ``side_margin`` of the estimated position), so noise about zero, swings
    at a side and a short swing at the start of a saturated step cannot make a crossing.
    A change of sign outside the window (the drive's burst at the start of a step, the
    plate still at rest) is none either, and the plate's later entry into the window
    does not make it one (S_PREV_SIGN 2: wait for the next change). A confirmed crossing
    counts only once the plate arrives beyond the window on the other side (S_PEND_DIR,
    :func:`_arrive`).
    """
    armed = s[S_ARMED]
    if armed == 0.0:
        return
    margin = p[P_MARGIN]
    xw = xa if armed > 0.0 else xb
    new_sign = xw > 0.0 if armed > 0.0 else xw < 0.0
    if not new_sign:
        s[S_PREV_SIGN] = 0.0
    elif s[S_PREV_SIGN] == 0.0:
        d = int(p[P_DELAY]) if law == LAW_9_16 else 0
        pos = buf[(hk - d + HIST) % HIST]
        if abs(pos - dz) < margin:
            s[S_CAND] = pos
            s[S_PREV_SIGN] = 1.0
        else:
            # the sign changed outside the window (the drive's burst at the start of a
            # step, while the plate still rests at the old side): no crossing until the
            # sign goes back and changes again
            s[S_PREV_SIGN] = 2.0
    thr = 0.5 * (-s[S_BL] if armed > 0.0 else s[S_BU])
    if s[S_PREV_SIGN] == 1.0 and abs(xw) > thr:
        # confirmed; it counts once the plate has arrived at the other side (a settling
        # swing near a rest close to the dead-zone flips x_e inside the window too, and
        # the plate then goes back to that rest)
        s[S_PEND_DIR] = armed
        s[S_PEND_POS] = s[S_CAND]
        s[S_ARMED] = 0.0
        s[S_PREV_SIGN] = 0.0


@njit(cache=True)
def _arrive(y: float, p: np.ndarray, s: np.ndarray, buf: np.ndarray) -> bool:
    """A confirmed crossing counts once the plate is beyond the window on the other side;
    if it goes back first, it was a swing. True when the position estimate changed."""
    pend = s[S_PEND_DIR]
    if pend == 0.0:
        return False
    margin = p[P_MARGIN]
    if pend * y < -margin:  # arrived: a down crossing (pend > 0) below, an up above
        s[S_PEND_DIR] = 0.0
        return _record_crossing(pend > 0.0, s[S_PEND_POS], p, s, buf)
    if pend * y > margin:  # back where it came from: no crossing
        s[S_PEND_DIR] = 0.0
    return False


@njit(cache=True)
def _update_edges(y: float, xa: float, xb: float, free: bool, p: np.ndarray, s: np.ndarray) -> bool:
    """Eqs. 9.15/9.16 at a side: the side arms the crossing trigger (a pending crossing
    from the other side may still confirm until the plate is three margins into the new
    side) and, once settled there and unsaturated, its edge moves toward the observer's
    disturbance estimate with a gain that falls with the edge's support."""
    margin = p[P_MARGIN]
    lim = p[P_MAXSTEP]
    gain = p[P_GAIN]
    pending = s[S_PREV_SIGN] == 1.0 and abs(y) < 3.0 * margin
    side = 1.0 if y > margin else (-1.0 if y < -margin else 0.0)
    if side != s[S_SIDE]:
        s[S_SIDE] = side
        s[S_SIDE_N] = 0.0
    s[S_SIDE_N] += 1.0
    settled = s[S_SIDE_N] > p[P_SETTLE]
    if y > margin:
        if s[S_ARMED] == 0.0 or (s[S_ARMED] < 0.0 and not pending):
            s[S_PREV_SIGN] = 0.0
            s[S_ARMED] = 1.0
        if free and settled:
            g = max(p[P_GAIN_MIN], gain / (1.0 + s[S_NU] / p[P_GAIN_HALF]))
            s[S_BU] = max(1e-3, s[S_BU] + _clip(g * (-xa - s[S_BU]), lim))
            s[S_NU] += 1.0
            return True
    elif y < -margin:
        if s[S_ARMED] == 0.0 or (s[S_ARMED] > 0.0 and not pending):
            s[S_PREV_SIGN] = 0.0
            s[S_ARMED] = -1.0
        if free and settled:
            g = max(p[P_GAIN_MIN], gain / (1.0 + s[S_NL] / p[P_GAIN_HALF]))
            s[S_BL] = min(-1e-3, s[S_BL] + _clip(g * (-xb - s[S_BL]), lim))
            s[S_NL] += 1.0
            return True
    return False


class KalmanDeadZoneEstimator:
    """Estimator for :class:`~core.control.law.ControlLaw`'s hook (eqs. 9.14–9.16).

    Parameters
    ----------
    initial : starting estimates (b_u [V], b_l [V], dzpos [deg])
    config : gains, bounds and the update law
    models : ``{"above", "below"}`` discrete models (default thesis Appendix A; see
        :func:`core.estimation.models.scaled_models` for a known temperature)
    weights : observer weights per side (default the thesis' observer weights)
    static_gain_from_law : on the first tick, give each side model the static gain of the
        control law's own model of that side (see :meth:`adopt_static_gains`)
    """

    def __init__(
        self,
        initial: DeadZone,
        config: KalmanAdaptationConfig | None = None,
        models: dict[str, DiscreteModel] | None = None,
        weights: dict[str, ObserverWeights] | None = None,
        *,
        static_gain_from_law: bool = True,
    ) -> None:
        self.config = cfg = config or KalmanAdaptationConfig()
        self._models = dict(models or THESIS_MODELS)
        self._weights = weights or {s: THESIS_WEIGHTS[s].observer for s in SIDE_NAMES}
        self.static_gain_from_law = static_gain_from_law
        self._follows = static_gain_from_law and cfg.follow_law_resistance
        m = self._models["above"].n_states + 1
        if self._models["below"].n_states + 1 != m:
            raise ValueError("the above and below models must have the same order")
        self._phi = np.zeros((2, m, m))
        self._vec = np.zeros((2, 3, m))
        self._x = np.zeros((3, m))
        self._xu = np.zeros((2, m - 1))
        self._g0 = np.zeros(2)
        self._build(self._models)
        self._p = np.zeros(N_P)
        self._p[P_GAIN] = cfg.edge_gain
        self._p[P_MAXSTEP] = cfg.max_edge_step_v
        self._p[P_MARGIN] = cfg.side_margin_deg
        self._p[P_DELAY] = cfg.delay_samples
        self._p[P_VLIM] = cfg.voltage_limit_v
        self._p[P_DZMIN] = cfg.min_dzpos_deg
        self._p[P_DZMAX] = cfg.max_dzpos_deg
        self._p[P_LAW] = LAW_CODES[cfg.law]
        self._p[P_NHALF] = max(1, cfg.n_crossings // 2)
        self._p[P_DZGAIN] = cfg.dz_gain_deg_per_v
        self._p[P_DZMAXSTEP] = cfg.max_dz_step_deg
        self._p[P_SETTLE] = cfg.settle_samples
        self._p[P_GAIN_HALF] = cfg.gain_halving_samples
        self._p[P_GAIN_MIN] = cfg.min_edge_gain
        self._p[P_RECOVER] = 1.0 if cfg.recover_position else 0.0
        # per RECOVER_SPAN samples at the models' sample period
        self._p[P_RECOVER_STEP] = (
            cfg.recover_speed_deg_per_s * RECOVER_SPAN * self._models["above"].h_s
        )
        self._s = np.zeros(N_S)
        self._buf = np.zeros(HIST + 2 * int(self._p[P_NHALF]))
        self._s[S_BU] = initial.b_u_v
        self._s[S_BU_GIVEN] = initial.b_u_v
        self._s[S_BL_GIVEN] = initial.b_l_v
        self._s[S_BL] = initial.b_l_v
        self._s[S_DZ] = initial.dzpos_deg
        self._started = False
        #: the law's resistance ratio when the static gains were last taken from it
        self._adopted_ratio = 1.0
        self.fault = False

    def _build(self, models: dict[str, DiscreteModel]) -> None:
        """Extended observers (Φ, Γ, C, Kalman predictor gain) and rest states per side."""
        for j, side in enumerate(SIDE_NAMES):
            phi, gam, c = disturbance_extended(models[side])
            k, _, _ = kalman_predictor_gain(models[side], self._weights[side])
            self._phi[j] = phi
            self._vec[j, 0] = gam.ravel()
            self._vec[j, 1] = c.ravel()
            self._vec[j, 2] = k.ravel()
            self._xu[j], self._g0[j] = steady_state_per_volt(models[side])
        self._models = models

    @property
    def static_gains_deg_per_v(self) -> tuple[float, float]:
        """The observers' static gains (above, below) [deg/V]."""
        return float(self._g0[0]), float(self._g0[1])

    def adopt_static_gains(self, law: object) -> bool:
        """Give each side model the static gain of ``law``'s model of that side.

        At rest on a side the observer's disturbance state settles at
        ``x_e = y/G(1) − v``; with the unit's static map ``v = b + y/K`` that is
        ``−b + y (1/G(1) − 1/K)``: an observer whose static gain ``G(1)`` is not the
        unit's ``K`` biases the edge by ``y (1/K − 1/G(1))`` at the rest angle ``y``
        (spread units differ by up to ±20 % in gain: 4–8 % on ``b_l`` at ``y`` ≈ −4°,
        whatever the temperature). The control law's models are the unit's own (the
        tuned law linearises the unit at its temperature; an identified set holds the
        unit's models), so their static gains are the ones to use; the observers keep
        their dynamics (``A``) and weights, only ``B`` is scaled. A law without models,
        or one running the thesis' generic models (they carry nothing of the unit nor
        of its temperature), leaves the given gains. Returns True when they changed.

        A law that follows the armature resistance (``resistance_ratio``: the running R
        over its models') runs at a static gain ∝ 1/R: the gains taken are its models'
        over that ratio (and :meth:`update` takes them again when the ratio changes, if
        ``follow_law_resistance``).
        """
        ratio = self._adopted_ratio = self._law_ratio(law)
        designs = [getattr(law, side, None) for side in SIDE_NAMES]
        law_models = [
            m for m in (getattr(d, "model", None) for d in designs) if isinstance(m, DiscreteModel)
        ]
        if len(law_models) != len(SIDE_NAMES):
            return False
        generic = all(
            np.allclose(m.A, THESIS_MODELS[s].A) and np.allclose(m.B, THESIS_MODELS[s].B)
            for m, s in zip(law_models, SIDE_NAMES, strict=True)
        )
        if generic:
            return False
        scaled: dict[str, DiscreteModel] = {}
        for j, side in enumerate(SIDE_NAMES):
            _, target = steady_state_per_volt(law_models[j])
            if not (np.isfinite(target) and target > 0):
                raise ValueError(f"the law's {side} model has static gain {target} deg/V")
            own = self._models[side]
            factor = target / ratio / float(self._g0[j])
            scaled[side] = make_model(own.A, own.B * factor, own.C, own.D, own.h_s)
        self._build(scaled)
        return True

    @property
    def b_u(self) -> float:
        return float(self._s[S_BU])

    @property
    def b_l(self) -> float:
        return float(self._s[S_BL])

    @property
    def dzpos(self) -> float:
        return float(self._s[S_DZ])

    @property
    def estimate(self) -> DeadZone:
        return DeadZone(self.b_u, self.b_l, self.dzpos)

    @property
    def disturbance_v(self) -> tuple[float, float]:
        """The two observers' x_e (above, below) [V]."""
        return float(self._x[0, -1]), float(self._x[1, -1])

    @property
    def confidence(self) -> Confidence:
        n = self.config.n_crossings
        dz = self._s[S_UP_N] + self._s[S_DN_N]
        if self.config.law == "9.14":
            dz = self._s[S_NDZ] / 50.0 * n
        return Confidence(
            min(1.0, float(self._s[S_NU]) / 500.0),
            min(1.0, float(self._s[S_NL]) / 500.0),
            min(1.0, float(dz) / n),
        )

    def _start(self, angle_deg: float) -> None:
        """Observers at rest at the present angle with their x_e at the edge's value."""
        y = angle_deg - self.dzpos
        edges = (self.b_u, self.b_l)
        law_14 = self.config.law == "9.14"
        for j in range(2):
            xe = 0.0 if law_14 else -edges[j]
            self._x[j, :-1] = self._xu[j] * (y / self._g0[j])
            self._x[j, -1] = xe
        self._buf[:HIST] = angle_deg
        # the coarse detector starts from the signs the observers start with
        self._s[S_RC_SA] = 1.0 if self._x[0, -1] > 0.0 else 0.0
        self._s[S_RC_SB] = 1.0 if self._x[1, -1] > 0.0 else 0.0
        self._started = True

    @staticmethod
    def _law_ratio(law: object) -> float:
        return float(getattr(law, "resistance_ratio", 1.0))

    def update(self, law: _Law, angle_deg: float, voltage_v: float) -> DeadZone | None:
        """The hook: one tick's data in, new estimates (or ``None``) out.

        The first tick adopts the law's static gains (if ``static_gain_from_law``; one
        Riccati solution per side) and starts the observers at rest; with
        ``follow_law_resistance`` they are adopted again whenever the law's resistance
        ratio changes.
        """
        if not self._started:
            if self.static_gain_from_law:
                self.adopt_static_gains(law)
            self._start(angle_deg)
        elif self._follows and self._law_ratio(law) != self._adopted_ratio:
            self.adopt_static_gains(law)
        u_d = voltage_v - law.compensation_v
        changed = kalman_tick(
            angle_deg,
            voltage_v,
            u_d,
            self.fault,
            self._p,
            self._phi,
            self._vec,
            self._x,
            self._s,
            self._buf,
        )
        if changed:
            s = self._s
            return DeadZone(float(s[S_BU]), float(s[S_BL]), float(s[S_DZ]))
        return None
