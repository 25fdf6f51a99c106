"""Dead-zone and friction from quasi-static experiments (thesis §4.4, §4.5, eq. 5.1).

Dead-zone (:func:`analyse_dead_zone`): an up-and-down voltage sweep through the
dead-zone. Two estimates of the edges are made:

* *crossings*: the voltage where the plate leaves (or enters) the limp-home band
  ``θ0 ± band`` in each direction; the edge is the mean of the up and down crossings
  and the hysteresis is their difference. Simple, but biased by ``band / K``;
* *branch fit* (the result's ``b_u_v``, ``b_l_v``): on each side, the quasi-static
  branch ``θ − θ0 = K (u − b)`` (eq. 5.1) is fitted by least squares to the samples
  with ``θ − θ0`` inside a fit window (away from the limp-home band and the
  overlapping springs), once for the rising and once for the falling part of the sweep.
  Friction moves the rising branch right and the falling branch left by the same
  voltage, so the mean of the two ``b`` is the friction-free edge.

Friction (:func:`analyse_friction`): a slow triangle wave around an operating point
off the dead-zone. Plotting ``u`` against ``θ``, the plate moves along an upper branch
while ``u`` rises and a lower one while it falls; with the spring's equivalent voltage
``s(θ)`` they are ``u = s(θ) ± f_k``. The kinetic (stop) voltage ``f_k`` is half their
gap, found by fitting both with one common slope. After a reversal at the top, the plate
was balanced at ``u = s(θ) + f_k`` and starts to move back only when ``u = s(θ) − f_s``:
the voltage change it needs is ``f_k + f_s``, so the break-away voltage is that change
minus the kinetic part (and likewise at the bottom).

Units: voltages in V, angles in degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class ExperimentDataError(ValueError):
    """Experiment data that cannot give the asked-for result; the message says why."""


def _pair(
    u: ArrayLike, y: ArrayLike, names: tuple[str, str] = ("u", "theta")
) -> tuple[FloatArray, FloatArray]:
    ua = np.asarray(u, dtype=np.float64).ravel()
    ya = np.asarray(y, dtype=np.float64).ravel()
    if ua.size != ya.size:
        raise ExperimentDataError(f"{names[0]} has {ua.size} samples but {names[1]} has {ya.size}")
    if ua.size < 10:
        raise ExperimentDataError(f"need at least 10 samples, got {ua.size}")
    if not (np.all(np.isfinite(ua)) and np.all(np.isfinite(ya))):
        raise ExperimentDataError("samples must be finite")
    return ua, ya


@dataclass(frozen=True, slots=True)
class BranchFit:
    """A quasi-static branch ``θ − θ0 = K (u − b)`` [K in deg/V, b in V]."""

    gain_deg_per_v: float
    edge_v: float
    n_samples: int


@dataclass(frozen=True, slots=True)
class DeadZoneResult:
    """The dead-zone of one unit from an up-and-down sweep.

    Attributes
    ----------
    limp_home_deg : rest angle with the motor off [deg]
    b_u_v, b_l_v : upper / lower edge from the branch fits (mean of rising and falling) [V]
    gain_above_deg_per_v, gain_below_deg_per_v : branch gains K_u, K_l [deg/V]
    b_u_up_v, b_u_down_v, b_l_up_v, b_l_down_v : band crossings in each sweep direction [V]
    b_u_crossing_v, b_l_crossing_v : mean of the up and down crossings [V]
    hysteresis_upper_v, hysteresis_lower_v : up crossing minus down crossing [V]
    hysteresis_v : mean of the two [V]
    branch_upper_up, branch_upper_down, branch_lower_up, branch_lower_down : the fits
    """

    limp_home_deg: float
    b_u_v: float
    b_l_v: float
    gain_above_deg_per_v: float
    gain_below_deg_per_v: float
    b_u_up_v: float
    b_u_down_v: float
    b_l_up_v: float
    b_l_down_v: float
    b_u_crossing_v: float
    b_l_crossing_v: float
    hysteresis_upper_v: float
    hysteresis_lower_v: float
    hysteresis_v: float
    branch_upper_up: BranchFit
    branch_upper_down: BranchFit
    branch_lower_up: BranchFit
    branch_lower_down: BranchFit


def limp_home_from_rest(angle_deg: ArrayLike, settle_fraction: float = 0.5) -> float:
    """Limp-home angle: mean of the last ``settle_fraction`` of a motor-off record [deg]."""
    a = np.asarray(angle_deg, dtype=np.float64).ravel()
    if a.size == 0:
        raise ExperimentDataError("the motor-off rest record is empty")
    if not 0 < settle_fraction <= 1:
        raise ValueError(f"settle_fraction must be in (0, 1], got {settle_fraction}")
    return float(np.mean(a[int(a.size * (1 - settle_fraction)) :]))


def _fit_branch(u: FloatArray, dtheta: FloatArray, mask: NDArray[np.bool_], what: str) -> BranchFit:
    n = int(np.count_nonzero(mask))
    if n < 5:
        raise ExperimentDataError(
            f"too few samples ({n}) in the fit window of the {what} branch; "
            "widen the sweep or the fit window"
        )
    slope, intercept = np.polyfit(u[mask], dtheta[mask], 1)
    if slope == 0:
        raise ExperimentDataError(f"the {what} branch is flat: the plate did not move")
    return BranchFit(float(slope), float(-intercept / slope), n)


def _first_crossing(u: FloatArray, x: FloatArray, level: float, rising: bool) -> float:
    """Voltage at the first sample where x crosses level (interpolated)."""
    hit = np.flatnonzero(x > level) if rising else np.flatnonzero(x < level)
    if hit.size == 0:
        return float("nan")
    k = int(hit[0])
    if k == 0:
        return float(u[0])
    x0, x1 = x[k - 1], x[k]
    frac = (level - x0) / (x1 - x0) if x1 != x0 else 1.0
    return float(u[k - 1] + frac * (u[k] - u[k - 1]))


def analyse_dead_zone(
    voltage_v: ArrayLike,
    angle_deg: ArrayLike,
    limp_home_deg: float,
    band_deg: float = 0.5,
    fit_above_deg: tuple[float, float] = (1.5, 5.0),
    fit_below_deg: tuple[float, float] = (-3.0, -1.0),
) -> DeadZoneResult:
    """Locate the dead-zone from one up-and-down sweep.

    Parameters
    ----------
    voltage_v, angle_deg : array_like, shape (n,)
        The sweep: the command rises from below ``b_l`` to above ``b_u`` and falls back
        (the turning point is the sample of highest voltage), and the measured angle.
    limp_home_deg : float
        Rest angle with the motor off (:func:`limp_home_from_rest`) [deg].
    band_deg : float
        Half-width of the limp-home band for the crossing estimate [deg].
    fit_above_deg, fit_below_deg : (float, float)
        Windows of ``θ − θ0`` used by the branch fits [deg].

    Raises
    ------
    ExperimentDataError
        If the sweep does not cross both edges in both directions or a fit window holds
        too few samples.

    Notes
    -----
    Only samples where the command is ramping are used (rising before the turning
    point, falling after it); holds and the plate's transient at the start are ignored.
    """
    u, theta = _pair(voltage_v, angle_deg, ("voltage_v", "angle_deg"))
    if not band_deg > 0:
        raise ValueError(f"band_deg must be positive, got {band_deg}")
    for name, (lo, hi) in (("fit_above_deg", fit_above_deg), ("fit_below_deg", fit_below_deg)):
        if not lo < hi:
            raise ValueError(f"{name}={(lo, hi)} must be an increasing pair")
    turn = int(np.argmax(u))
    if turn < 5 or turn > u.size - 5:
        raise ExperimentDataError("the sweep must rise to its highest voltage and fall back")
    dtheta = theta - limp_home_deg
    # only the ramps: holds (and the plate's transient at the start) are left out
    k = np.arange(1, u.size)
    rising = k[(k <= turn) & (np.diff(u) > 0)]
    falling = k[(k > turn) & (np.diff(u) < 0)]
    if rising.size < 5 or falling.size < 5:
        raise ExperimentDataError("the sweep must rise to its highest voltage and fall back")
    u_up, d_up = u[rising], dtheta[rising]
    u_dn, d_dn = u[falling], dtheta[falling]
    # crossings: rising part enters the band from below, then leaves it above;
    # falling part enters from above, then leaves it below
    b_l_up = _first_crossing(u_up, d_up, -band_deg, rising=True)
    k_in = np.flatnonzero(d_up > -band_deg)
    b_u_up = (
        _first_crossing(u_up[k_in[0] :], d_up[k_in[0] :], band_deg, rising=True)
        if k_in.size
        else float("nan")
    )
    b_u_dn = _first_crossing(u_dn, d_dn, band_deg, rising=False)
    k_in = np.flatnonzero(d_dn < band_deg)
    b_l_dn = (
        _first_crossing(u_dn[k_in[0] :], d_dn[k_in[0] :], -band_deg, rising=False)
        if k_in.size
        else float("nan")
    )
    crossings = {"b_l_up": b_l_up, "b_u_up": b_u_up, "b_u_down": b_u_dn, "b_l_down": b_l_dn}
    missing = [k for k, v in crossings.items() if not np.isfinite(v)]
    if missing:
        raise ExperimentDataError(
            f"the sweep never crossed the limp-home band for {', '.join(missing)}: "
            "sweep further on both sides of the dead-zone"
        )

    def window(d: FloatArray, lim: tuple[float, float]) -> NDArray[np.bool_]:
        return (d >= lim[0]) & (d <= lim[1])

    fu_up = _fit_branch(u_up, d_up, window(d_up, fit_above_deg), "upper rising")
    fu_dn = _fit_branch(u_dn, d_dn, window(d_dn, fit_above_deg), "upper falling")
    fl_up = _fit_branch(u_up, d_up, window(d_up, fit_below_deg), "lower rising")
    fl_dn = _fit_branch(u_dn, d_dn, window(d_dn, fit_below_deg), "lower falling")
    hyst_u = b_u_up - b_u_dn
    hyst_l = b_l_up - b_l_dn
    return DeadZoneResult(
        limp_home_deg=float(limp_home_deg),
        b_u_v=0.5 * (fu_up.edge_v + fu_dn.edge_v),
        b_l_v=0.5 * (fl_up.edge_v + fl_dn.edge_v),
        gain_above_deg_per_v=0.5 * (fu_up.gain_deg_per_v + fu_dn.gain_deg_per_v),
        gain_below_deg_per_v=0.5 * (fl_up.gain_deg_per_v + fl_dn.gain_deg_per_v),
        b_u_up_v=b_u_up,
        b_u_down_v=b_u_dn,
        b_l_up_v=b_l_up,
        b_l_down_v=b_l_dn,
        b_u_crossing_v=0.5 * (b_u_up + b_u_dn),
        b_l_crossing_v=0.5 * (b_l_up + b_l_dn),
        hysteresis_upper_v=hyst_u,
        hysteresis_lower_v=hyst_l,
        hysteresis_v=0.5 * (hyst_u + hyst_l),
        branch_upper_up=fu_up,
        branch_upper_down=fu_dn,
        branch_lower_up=fl_up,
        branch_lower_down=fl_dn,
    )


# --- friction ----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class FrictionResult:
    """Friction at one operating point from a triangle wave, as motor voltages.

    Attributes
    ----------
    breakaway_v : voltage beyond the kinetic balance needed to start moving (static) [V]
    stop_v : kinetic (Coulomb) friction voltage: half the gap between the branches [V]
    slope_v_per_deg : common slope of the branches du/dθ (inverse static gain) [V/deg]
    reversal_changes_v : voltage change needed to move after each reversal [V]
    n_reversals : reversals used
    """

    breakaway_v: float
    stop_v: float
    slope_v_per_deg: float
    reversal_changes_v: tuple[float, ...]
    n_reversals: int


def analyse_friction(
    voltage_v: ArrayLike,
    angle_deg: ArrayLike,
    move_threshold_deg: float = 0.15,
    lag_s: float = 0.0,
    h_s: float = 1e-3,
) -> FrictionResult:
    """Break-away and stop voltages from a slow triangle wave (method in the module doc).

    Parameters
    ----------
    voltage_v, angle_deg : array_like, shape (n,)
        Triangle-wave command and measured angle; the wave must reverse at least twice
        and move the plate on every half-period.
    move_threshold_deg : float
        The plate counts as moving once it has left its angle at the reversal by this
        much in the new direction (a few times the sensor noise) [deg].
    lag_s : float
        The plate's lag behind a slow ramp (for a first-order response, its time
        constant; e.g. ``StepResponse.time_constant_s``) [s]. While the command ramps at
        rate r the plate follows ``u(t − lag)``, which widens the branch gap by
        ``2·r·lag`` and delays the start after a reversal by ``r·lag``; both are removed.
    h_s : float
        Sample period [s].

    Notes
    -----
    The first monotone part of the wave is not used for break-away (its start is not a
    reversal); the first and last parts (partial half-periods) are skipped if the plate
    does not move in them. A plate that creeps rather than jumps after break-away adds at
    most ``move_threshold_deg · slope`` to each reversal change.
    """
    u, theta = _pair(voltage_v, angle_deg, ("voltage_v", "angle_deg"))
    if not move_threshold_deg > 0:
        raise ValueError(f"move_threshold_deg must be positive, got {move_threshold_deg}")
    if not lag_s >= 0:
        raise ValueError(f"lag_s must be >= 0, got {lag_s}")
    du = np.diff(u)
    direction = np.sign(du)
    # carry the last direction across flat samples
    for i in range(1, direction.size):
        if direction[i] == 0:
            direction[i] = direction[i - 1]
    rev = np.flatnonzero(np.diff(direction) != 0) + 1  # index of the turning sample
    bounds = [0, *rev.tolist(), u.size - 1]
    if len(bounds) < 4:
        raise ExperimentDataError(
            f"the triangle wave reversed {len(bounds) - 2} times; need at least two reversals"
        )
    moving_rows: list[tuple[float, float, float]] = []  # (theta, u, +1/-1)
    changes: list[tuple[int, float]] = []  # (segment, voltage change) for later correction
    for s in range(len(bounds) - 1):
        a, b = bounds[s], bounds[s + 1]
        sign = float(direction[min(a, direction.size - 1)])
        seg_t = theta[a : b + 1]
        seg_u = u[a : b + 1]
        moved = np.flatnonzero(sign * (seg_t - seg_t[0]) > move_threshold_deg)
        if moved.size == 0 and s in (0, len(bounds) - 2):
            continue  # the partial first and last parts may be too short to move
        if moved.size == 0:
            raise ExperimentDataError(
                f"the plate did not move in part {s} of the triangle wave "
                f"(starting at {seg_u[0]:.3f} V): increase the amplitude"
            )
        k = int(moved[0])
        lag_v = abs(float(seg_u[-1] - seg_u[0])) / (max(b - a, 1) * h_s) * lag_s
        if s > 0:
            changes.append((s, max(float(abs(seg_u[k] - seg_u[0])) - lag_v, 0.0)))
        for tt, uu in zip(seg_t[k:], seg_u[k:], strict=True):
            moving_rows.append((tt, uu - sign * lag_v, sign))
    rows = np.array(moving_rows)
    up = rows[:, 2] > 0
    if np.count_nonzero(up) < 3 or np.count_nonzero(~up) < 3:
        raise ExperimentDataError("too few moving samples on one of the branches")
    # u = g·θ + c_up·[up] + c_down·[down]
    design = np.column_stack([rows[:, 0], up.astype(float), (~up).astype(float)])
    (g, c_up, c_dn), *_ = np.linalg.lstsq(design, rows[:, 1], rcond=None)
    stop = 0.5 * float(c_up - c_dn)
    reversal = tuple(c for _, c in changes)
    breakaway = float(np.mean(reversal)) - stop
    return FrictionResult(
        breakaway_v=breakaway,
        stop_v=stop,
        slope_v_per_deg=float(g),
        reversal_changes_v=reversal,
        n_reversals=len(reversal),
    )
