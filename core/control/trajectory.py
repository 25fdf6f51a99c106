"""Two-degree-of-freedom tracking: the compiled tick of the trajectory law, by mode.

A step in the reference is not handed to the feedback as a step: the plan
(:mod:`core.control.plan`) turns it into a smooth trajectory ``θ_d(t)``, the plant's
inverse along it (:mod:`core.control.feedforward`, the model of
:mod:`core.control.inverse`) gives the voltage that would move an ideal plate exactly on
it, and the LQG designs of the two regions (physical state basis ``[θ, ω, i]``, one
shared observer whose matrices switch with the trajectory's side) see only the
deviation ``y − θ_d`` and the voltage beyond the feed-forward, so the loop's own gains
need not make the step: they correct what the model does not know.

:func:`tick_trajectory` decides the tick's mode and hands it to that mode's kernel; the
settings are a :class:`~core.control.trajectory_config.TrajectoryConfig` record and the
state a :data:`~core.control.trajectory_config.STATE_DTYPE` record.

* *tracking* (:func:`tracking_tick`, then :func:`observer_tick` or
  :func:`observer_tick_current` and :func:`observer_predict`): feed-forward plus the
  LQG on the deviation.
* *positioning* (:func:`position_tick`): static friction below the dead-zone (seven
  times that above) makes the last hundredth of a degree a stick-slip lottery for a
  feedback loop: a stuck plate is pushed until it breaks away, and jumps. Once the plan
  has nearly arrived and the plate has stopped, positioning holds the plate at the
  model's friction-free holding voltage for its angle (the middle of its friction band,
  so it stays put), and while the averaged error is beyond ``knock_band_deg``
  (``knock_short_band_deg`` short of the target, where a knock risks overshoot) it
  knocks the plate toward the target with bipolar pulses (``+A`` for ``knock_width``
  samples, then ``-A``, which takes the armature current back): the excess torque lasts
  about a millisecond, so a knock moves the plate far less than a breakaway under
  feedback. The amplitude starts just above the estimated static friction and learns
  from each knock's result.
* *hold* (:func:`hold_tick`): the older hold of a settled plate's mean voltage, for
  laws without positioning.
* *crossing* (:func:`crossing_tick`): through the dead-zone the plate cannot move
  faster than the armature flips its current by both preloads (``L ΔI / V``): until
  then it sits at limp-home against the far spring's preload, whatever a plan says, and
  a plan that runs on leaves the loop behind it to catch up and overshoot. With
  *crossing stop* the plan stops at the near edge of the overlap band, a one-sample
  current controller drives the armature current to the far edge's holding value
  (``b / R``), and the plan starts again from rest at the far edge, at the bandwidth of
  what remains of the step. Inside the band the plate goes where the current puts it,
  so for a target just beyond the band's far edge the flip runs along a ramp
  (``cross_ramp_a_ms``) instead of at full voltage, which threw the plate out of the
  band and past such a target.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from core.control.feedforward import current_demand, feedforward, feedforward_step, spring_voltage
from core.control.inverse import M_DECAY, M_FL, M_KM, M_L, M_R, PackedModel
from core.control.kernel import C_B_L, C_B_U, C_DZPOS, S_COMP, S_REGION, S_UD, S_V
from core.control.plan import advance_plan
from core.plant.params import DEG

#: a record of a one-element structured array (numba reads its fields by name)
Record = Any


@njit(cache=True)
def tick_trajectory(
    y_deg: float,
    i_meas_a: float,
    adapting: bool,
    law_cfg: np.ndarray,
    tc: np.ndarray,
    plans: np.ndarray,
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
    win: np.ndarray,
    pair: np.ndarray,
    st: np.ndarray,
) -> float:
    """One tick of the trajectory-tracking law: measured angle in, motor voltage out.

    Decides the mode, advances the plan and hands the tick to that mode's kernel. ``tc``/``ts``:
    config and state records; ``plans``: ``[Φ | Γ]`` of the step's plan and of the plan after a
    crossing; ``win``: the error and voltage windows (rows 0, 1); ``mp`` … ``lv``: the fields of
    a :class:`~core.control.inverse.PackedModel` (a record argument costs the dispatcher µs);
    the region designs' arrays as in :mod:`core.control.kernel` (``xh[0]``, ``xi[0]``: the
    shared observer and integrator; ``kkc``: the observer gains for [angle, current]).
    """
    c = tc[0]
    s = ts[0]
    model = PackedModel(mp, ua, uv, la, lv)
    r = s.target
    dz, b_u, b_l = law_cfg[C_DZPOS], law_cfg[C_B_U], law_cfg[C_B_L]
    k = s.k
    done, mean_e = _update_modes(y_deg, adapting, s, c, win[0], dz, b_u, b_l, model)
    quiet = c.measured_current and not adapting
    # the plan's present point; advance it for the next tick (after a crossing it
    # starts again from rest, at the bandwidth of what remains of the step)
    p_d, v_d, a_d, j_d = s.p, s.v, s.a, s.j
    plan = plans[1] if s.crossed else plans[0]
    s.p, s.v, s.a, s.j = advance_plan(plan, p_d, v_d, a_d, j_d, r)
    if c.cross_band_deg > 0.0 and not adapting:
        dirn = 1.0 if r > dz else -1.0
        i_now = i_meas_a if i_meas_a == i_meas_a else s.i_model
        _start_crossing(s, c, p_d, i_now, dirn, dz, b_u, b_l, model.p)
        if s.crossing:
            return crossing_tick(s, c, y_deg, p_d, i_now, dirn, dz, model.p, xh, st)
    if s.held:
        return hold_tick(s, c, model.p, st)
    if s.positioning:
        i_a = i_meas_a if quiet else math.nan
        v = position_tick(y_deg, c, s, dz, b_u, b_l, model, i_a)
        st[S_V] = v
        _track_current(s, c, v, 0.0, model.p)
        return v
    stuck = done and k >= win.shape[1] and r < dz - c.below_margin_deg
    # a plate static friction holds off target below the dead-zone is moved by the
    # angle-only observer, whose noise-driven ripple works the friction like a dither
    use_i = quiet and i_meas_a == i_meas_a and not (stuck and abs(mean_e) > c.dither_band_deg)
    pair[0, 0], pair[0, 1], pair[0, 2] = p_d, v_d, a_d
    pair[1, 0], pair[1, 1], pair[1, 2] = s.p, s.v, s.a
    vff = _feedforward_at(c, pair, j_d, dz, b_u, b_l, model)
    j = 0 if p_d >= dz else 1
    v = tracking_tick(y_deg, c, vff, j, use_i, p_d, model.p, ll, xh, xi)
    if use_i:
        i_d = current_demand(p_d, v_d, a_d, dz, b_u, b_l, model)
        observer_tick_current(y_deg - p_d, i_meas_a - i_d, j, co, kkc, xh)
    else:
        observer_tick(y_deg - p_d, j, co, kk, xh)
    vlim = c.voltage_limit_v
    u_obs = v - vff if quiet and c.observe_raw_feedforward else v - min(vlim, max(-vlim, vff))
    observer_predict(u_obs, j, phic if use_i else phi, gam, xh)
    return _after_tracking(s, c, y_deg, v, vff, v_d, j, k, win[1], dz, b_u, b_l, model, st)


@njit(cache=True, inline="always")
def _update_modes(
    y_deg: float,
    adapting: bool,
    s: Record,
    c: Record,
    ebuf: np.ndarray,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
) -> tuple[bool, float]:
    """The error window's new sample, then entry to and exit from positioning and the
    hold; returns whether the plan has arrived and the window's mean error [deg]."""
    r = s.target
    k = s.k
    mean_e, spread = _error_window(ebuf, k, y_deg - r)
    s.k = k + 1
    done = abs(r - s.p) < c.arrived_deg and abs(s.v) < c.arrived_deg_s
    # while an estimator adapts: no hold (a plate held in static friction tells the
    # disturbance observer about friction, not about the edges), nor the measured
    # current (the estimators read the edges from the voltage the angle-only
    # observer's ripple works against friction with)
    kband = 0.0 if adapting else c.knock_band_deg
    band = 0.0 if adapting or kband > 0.0 else c.hold_band_deg
    _update_positioning(s, c, ebuf, k, mean_e, kband, dz, b_u, b_l, model)
    _update_hold(s, c, done, k, ebuf.shape[0], mean_e, spread, band, dz)
    return done, mean_e


@njit(cache=True, inline="always")
def _error_window(ebuf: np.ndarray, k: int, e: float) -> tuple[float, float]:
    """Store the tick's error; the window's mean and spread (max − min) [deg]."""
    nb = ebuf.shape[0]
    ebuf[k % nb] = e
    mean_e = 0.0
    lo = 1e9
    hi = -1e9
    for q in range(nb):
        mean_e += ebuf[q]
        lo = min(lo, ebuf[q])
        hi = max(hi, ebuf[q])
    mean_e /= nb
    return mean_e, hi - lo


@njit(cache=True)
def _update_positioning(
    s: Record,
    c: Record,
    ebuf: np.ndarray,
    k: int,
    mean_e: float,
    kband: float,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
) -> None:
    """Leave positioning when the plate is off target; enter it below the dead-zone once
    the plan has (nearly) arrived and the plate has stopped (the newer and older halves
    of its last samples agree)."""
    r = s.target
    if s.positioning:
        if kband == 0.0 or abs(mean_e) > c.knock_release_deg:
            s.positioning = False
        return
    if not (
        kband > 0.0
        and k >= 2 * c.knock_still
        and r < dz - c.knock_dz_margin_deg
        and abs(r - s.p) < c.knock_near_deg
        and abs(s.v) < c.knock_near_deg_s
    ):
        return
    still, new_half = _resting(ebuf, k, c)
    if not still:
        return
    half = c.knock_still
    s.positioning = True
    s.knock_left = 0
    # the window's newer half is the first estimate of where it rests
    s.knock_count = c.knock_settle + half
    s.knock_sum = new_half
    s.knock_e0 = math.nan
    if s.knock_amp == 0.0:
        s.knock_amp = knock_amplitude(
            c.knock_width, c.h_s, model.p, c.knock_gain, c.static_per_kinetic
        )
    s.knock_base, _, _ = spring_voltage(r + new_half / half - dz, b_u, b_l, model)


@njit(cache=True, inline="always")
def _resting(ebuf: np.ndarray, k: int, c: Record) -> tuple[bool, float]:
    """Whether the last two halves of ``knock_still`` errors tell a plate at rest near
    the target, and the newer half's sum [deg]."""
    nb = ebuf.shape[0]
    half = c.knock_still
    old_half = 0.0
    new_half = 0.0
    lo = 1e9
    hi = -1e9
    for q in range(half):
        a_new = ebuf[(k - q) % nb]
        a_old = ebuf[(k - half - q) % nb]
        new_half += a_new
        old_half += a_old
        lo = min(lo, a_new, a_old)
        hi = max(hi, a_new, a_old)
    still = (
        abs(new_half - old_half) / half < c.knock_still_deg
        and hi - lo < c.knock_still_spread_deg
        and abs(new_half / half) < c.knock_release_deg
    )
    return still, new_half


@njit(cache=True, inline="always")
def _update_hold(
    s: Record,
    c: Record,
    done: bool,
    k: int,
    nb: int,
    mean_e: float,
    spread: float,
    band: float,
    dz: float,
) -> None:
    """Release a hold off target or on a new plan; take one once the plan has arrived
    and the window's errors lie within the band."""
    if s.held:
        if not done or abs(mean_e) > c.hold_release_deg:
            s.held = False
    elif (
        band > 0.0
        and done
        and k >= nb
        and abs(mean_e) < band
        and spread < c.hold_spread * band
        and (not c.hold_below_only or s.target < dz - c.below_margin_deg)
    ):
        s.held = True


@njit(cache=True, inline="always")
def _start_crossing(
    s: Record,
    c: Record,
    p_d: float,
    i_now: float,
    dirn: float,
    dz: float,
    b_u: float,
    b_l: float,
    mp: np.ndarray,
) -> None:
    """Stop the plan where it reaches the overlap band on its way to a target beyond:
    the plate stops there, against the far spring's preload, until the armature current
    has flipped (``L ΔI / V``), so the plan stops too."""
    xw = c.cross_band_deg
    r = s.target
    if (
        not s.crossing
        and not s.crossed
        and dirn * (r - dz) > xw
        and dirn * (s.p - dz) > -xw
        and dirn * (p_d - dz) < xw
    ):
        s.crossing = True
        s.cross_count = 0
        s.cross_i_far = (b_u if dirn > 0.0 else b_l) / mp[M_R]
        s.cross_ramp = i_now if dirn * (r - dz) < xw + c.cross_short_deg else math.nan


@njit(cache=True)
def crossing_tick(
    s: Record,
    c: Record,
    y_deg: float,
    p_d: float,
    i_now: float,
    dirn: float,
    dz: float,
    mp: np.ndarray,
    xh: np.ndarray,
    st: np.ndarray,
) -> float:
    """One tick of a crossing stop: the plan waits at the band's edge while a one-sample
    current controller takes the armature current to the far edge's holding value (along
    a ramp for a target close beyond the band, where the plate goes where the current
    puts it and a flip at full voltage threw it past); then the plan starts again from
    rest where the plate is."""
    s.cross_count += 1
    ifar = s.cross_i_far
    i_set = ifar
    if s.cross_ramp == s.cross_ramp:
        s.cross_ramp += dirn * c.cross_ramp_a_ms * c.h_s * 1e3
        if dirn * (s.cross_ramp - ifar) < 0.0:
            i_set = s.cross_ramp
    s.p, s.v, s.a, s.j = p_d, 0.0, 0.0, 0.0
    for q in range(xh.shape[1]):
        xh[0, q] = 0.0
    if dirn * (i_now - ifar) >= -c.cross_done_a or s.cross_count > c.cross_max:
        s.crossing = False
        s.crossed = True
        s.p = dz + dirn * max(c.cross_band_deg, dirn * (y_deg - dz))
    v = _current_to(i_set, i_now, c, mp)
    _track_current(s, c, v, 0.0, mp)
    st[S_V] = v
    st[S_REGION] = 0 if dirn > 0.0 else 1
    return v


@njit(cache=True)
def hold_tick(s: Record, c: Record, mp: np.ndarray, st: np.ndarray) -> float:
    """One tick of the hold: the settled plate's mean voltage."""
    st[S_V] = s.v_hold
    _track_current(s, c, s.v_hold, 0.0, mp)
    return s.v_hold


@njit(cache=True)
def knock_amplitude(
    w: int, h_s: float, p: np.ndarray, gain: float, static_per_kinetic: float
) -> float:
    """First knock's amplitude [V]: ``gain`` times the pulse that just brings the
    armature current to the static friction below the dead-zone from a plate held at the
    centre of its friction band (``w`` samples of ``+A`` raise the current by
    ``A (1 - e^(-w h R/L)) / R``)."""
    rise = 1.0 - math.exp(-w * h_s * p[M_R] / p[M_L])
    return gain * static_per_kinetic * p[M_FL] / rise


@njit(cache=True)
def position_tick(
    y_deg: float,
    c: Record,
    s: Record,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
    i_a: float,
) -> float:
    """One tick of impulsive positioning of a plate static friction holds off target.

    The plate is held at the centre of its friction band (the model's friction-free
    holding voltage at its angle), so it stays where it is; while the mean error over
    the last samples is beyond ``knock_band_deg``, a bipolar pulse (``+A`` for ``w``
    samples, then ``-A`` for ``w``, which takes the armature current back) knocks it
    toward the target, and the next knock waits until the plate has stopped and its
    position has been averaged. The amplitude learns from each knock's result
    (:func:`_learn_amplitude`) and is kept across steps, so the unit's own static
    friction sets it.

    ``i_a`` is the measured armature current [A], NaN when the law does not regulate
    it; when given, a hold brings the current to the holding value (:func:`_hold`).
    """
    if s.knock_left > 0:
        return _knocking(s, c)
    # the plate's mean error since it stopped (a few samples after the knock), over a
    # growing window: the longer it rests, the surer the estimate
    s.knock_count += 1
    cnt = s.knock_count
    if cnt > c.knock_settle:
        s.knock_sum += y_deg - s.target
    if cnt < c.knock_settle + c.knock_wait:
        return _hold(s, c, model.p, i_a)
    e = s.knock_sum / (cnt - c.knock_settle)
    band = c.knock_band_deg
    if s.knock_e0 == s.knock_e0:
        _learn_amplitude(s, c, e, band)
    # short of the target, a knock risks overshoot: there the band is the wider
    # knock_short_band_deg
    if e * s.direction < 0.0:
        band = max(band, c.knock_short_band_deg)
    if abs(e) <= band:
        return _hold(s, c, model.p, i_a)
    s.knock_count = 0
    s.knock_sum = 0.0
    # the plate moved a little: the holding voltage at its new angle
    s.knock_base, _, _ = spring_voltage(s.target + e - dz, b_u, b_l, model)
    s.knock_sign = -1.0 if e > 0.0 else 1.0
    s.knock_e0 = e
    s.knock_left = 2 * c.knock_width - 1
    return s.knock_base + _knock(s, c) * s.knock_sign


@njit(cache=True, inline="always")
def _knocking(s: Record, c: Record) -> float:
    """A knock's sample: ``+A`` for its first half, ``-A`` for its second."""
    left = s.knock_left
    a = _knock(s, c) * s.knock_sign
    v = s.knock_base + (a if left > c.knock_width else -a)
    s.knock_left = left - 1
    s.knock_count = 0
    s.knock_sum = 0.0
    return v


@njit(cache=True, inline="always")
def _learn_amplitude(s: Record, c: Record, e: float, band: float) -> None:
    """The amplitude from the last knock's result (no motion: larger; past the target:
    smaller, more so after a large move; short of it, off the band: a little larger)."""
    e0 = s.knock_e0
    moved = (e - e0) * s.knock_sign
    if moved < c.knock_no_motion_deg:
        s.knock_amp = min(c.voltage_limit_v, c.knock_grow * s.knock_amp)
    elif abs(e) > band and e * e0 < 0.0:
        # past the target: the move grows steeply with the amplitude's excess over the
        # friction's threshold, so a moderate step back
        s.knock_amp *= c.knock_back_far if moved > c.knock_far_ratio * abs(e0) else c.knock_back
    elif abs(e) > band:
        s.knock_amp *= c.knock_short_grow
    s.knock_e0 = math.nan


@njit(cache=True, inline="always")
def _hold(s: Record, c: Record, mp: np.ndarray, i_a: float) -> float:
    """The holding voltage [V]; with the current measured (``i_a`` not NaN), the voltage
    that brings the armature current to the holding value in one sample. Positioning may
    take over from a loop that has just pumped the current; at the holding voltage that
    excess decays only with L/R and drives the plate on."""
    if i_a != i_a:
        return s.knock_base
    return _current_to(s.knock_base / mp[M_R], i_a, c, mp)


@njit(cache=True, inline="always")
def _current_to(i_set: float, i_now: float, c: Record, mp: np.ndarray) -> float:
    """The voltage [V] that takes the armature current from ``i_now`` to ``i_set`` [A] in
    one sample (the current decays by ``M_DECAY`` per sample at standstill), within the
    motor's limit."""
    a_rl = mp[M_DECAY]
    v = mp[M_R] * (i_set - a_rl * i_now) / (1.0 - a_rl)
    return min(c.voltage_limit_v, max(-c.voltage_limit_v, v))


@njit(cache=True, inline="always")
def _track_current(s: Record, c: Record, v: float, om: float, mp: np.ndarray) -> None:
    """The armature's model current after a sample of ``v`` at speed ``om`` [rad/s] (what
    a crossing stop goes by when the current is not measured)."""
    if c.cross_band_deg > 0.0:
        a = mp[M_DECAY]
        s.i_model = a * s.i_model + (1.0 - a) * (v - mp[M_KM] * om) / mp[M_R]


@njit(cache=True, inline="always")
def _knock(s: Record, c: Record) -> float:
    """The knock's amplitude [V], limited so that neither polarity saturates (a clipped
    half would leave a net current impulse, and push the plate the wrong way)."""
    return max(0.0, min(s.knock_amp, c.voltage_limit_v - abs(s.knock_base)))


@njit(cache=True, inline="always")
def _feedforward_at(
    c: Record,
    pair: np.ndarray,
    j_d: float,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
) -> float:
    """The plan's feed-forward voltage [V], unclipped: the continuous inverse at the
    present point (``pair[0]`` with jerk ``j_d``), or with ``discrete_feedforward`` the
    armature's exact step from it to the next point (``pair[1]``)."""
    if c.discrete_feedforward:
        return feedforward_step(pair[0], pair[1], c.h_s, dz, b_u, b_l, model)
    p = pair[0]
    return feedforward(p[0], p[1], p[2], j_d, dz, b_u, b_l, model)[0]


@njit(cache=True)
def tracking_tick(
    y_deg: float,
    c: Record,
    vff_raw: float,
    j: int,
    use_i: bool,
    p_d: float,
    mp: np.ndarray,
    ll: np.ndarray,
    xh: np.ndarray,
    xi: np.ndarray,
) -> float:
    """The loop's voltage [V]: the clipped feed-forward plus the LQG's feedback on the
    deviation from the plan (with the current measured and ``torque_disturbance``, the
    current's deviation is regulated to the standing current that cancels the torque),
    and the integrator of the tracking error unless that pushes further into
    saturation."""
    vmax = c.voltage_limit_v
    vff = min(vmax, max(-vmax, vff_raw))
    n = xh.shape[1] - 1
    u_fb = -ll[j, n] * xi[0] - xh[0, n]
    for q in range(n):
        u_fb -= ll[j, q] * xh[0, q]
    if use_i and c.torque_disturbance:
        u_fb -= ll[j, 2] * xh[0, n] / mp[M_R]
    v = min(vmax, max(-vmax, vff + u_fb))
    u_a = v - vff
    ey = y_deg - p_d
    li = ll[j, n]
    if not (u_a != u_fb and (u_fb - u_a) * (-li) * (-ey) > 0.0):
        xi[0] += c.h_s * (-ey)
    return v


@njit(cache=True)
def observer_tick(ey: float, j: int, co: np.ndarray, kk: np.ndarray, xh: np.ndarray) -> None:
    """The angle-only observer's correction (into scratch row 3) from the deviation
    ``ey`` of the angle from the plan."""
    m = xh.shape[1]
    innov = ey
    for q in range(m):
        innov -= co[j, q] * xh[0, q]
    for q in range(m):
        xh[3, q] = kk[j, q] * innov


@njit(cache=True)
def observer_tick_current(
    ey: float, ei: float, j: int, co: np.ndarray, kkc: np.ndarray, xh: np.ndarray
) -> None:
    """The two-output observer's correction (into scratch row 3): the angle's deviation
    from the plan and the measured current's ``ei`` from the plan's demand (state 2 of
    the physical basis), each with its own gains."""
    m = xh.shape[1]
    innov = ey
    for q in range(m):
        innov -= co[j, q] * xh[0, q]
    innov_i = ei - xh[0, 2]
    for q in range(m):
        xh[3, q] = kkc[j, 0, q] * innov + kkc[j, 1, q] * innov_i


@njit(cache=True)
def observer_predict(u_obs: float, j: int, ph: np.ndarray, gam: np.ndarray, xh: np.ndarray) -> None:
    """``x̂ ← Φ x̂ + Γ u + correction`` in place (via scratch row 2)."""
    m = xh.shape[1]
    for q in range(m):
        acc = gam[j, q] * u_obs + xh[3, q]
        for s in range(m):
            acc += ph[j, q, s] * xh[0, s]
        xh[2, q] = acc
    for q in range(m):
        xh[0, q] = xh[2, q]


@njit(cache=True, inline="always")
def _after_tracking(
    s: Record,
    c: Record,
    y_deg: float,
    v: float,
    vff_raw: float,
    v_d: float,
    j: int,
    k: int,
    vbuf: np.ndarray,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
    st: np.ndarray,
) -> float:
    """Book-keeping of a tracking tick: the voltage window's mean (a later hold's
    voltage), the dead-zone compensation the voltage holds as an estimator sees it (the
    edge at the measured angle, the thesis' ``u = u_d + b``), the model current and the
    telemetry."""
    nb = vbuf.shape[0]
    vbuf[k % nb] = v
    total = 0.0
    for q in range(nb):
        total += vbuf[q]
    s.v_hold = total / nb
    _, _, comp = spring_voltage(y_deg - dz, b_u, b_l, model)
    s.comp = comp
    s.ff = min(c.voltage_limit_v, max(-c.voltage_limit_v, vff_raw))
    _track_current(s, c, v, v_d * DEG, model.p)
    st[S_V] = v
    st[S_REGION] = j
    st[S_UD] = v - comp
    st[S_COMP] = comp
    return v
