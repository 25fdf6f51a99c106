"""The plant's inverse along the trajectory plan, compiled for the tick.

The voltage that would move an ideal plate exactly on the plan
(``J θ̈ = Km i − T_spring(θ) − D θ̇ − F_c sgn θ̇``, ``L i̇ = u − R i − Km θ̇``)::

    i_d = (J α_d + D ω_d + T_s(θ_d) + F_c s(ω_d)) / Km
    u_ff = L di_d/dt + R i_d + Km ω_d

with the spring torque from the dead-zone estimates (``b_u``, ``b_l`` and the position,
so an adaptation's estimates move it) plus the spring maps' rise away from limp-home,
falling linearly to zero inside the overlap band. The model is the record of
:meth:`core.control.inverse.InverseModel.pack`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from core.control.inverse import (
    M_BAND,
    M_DL,
    M_DU,
    M_FL,
    M_FU,
    M_J,
    M_KM,
    M_L,
    M_R,
    M_V0,
    PackedModel,
)
from core.plant.params import DEG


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
    model: PackedModel,
) -> tuple[float, float, float]:
    """Static holding voltage at an offset from the dead-zone position.

    Returns (voltage [V], its slope [V/deg], the preload part [V]): the edge plus the
    spring's rise, falling linearly to zero inside the overlap band.
    """
    w = model.p[M_BAND]
    if off_deg >= w:
        r, s = _rise(off_deg, model.above_deg, model.above_v)
        return b_u + r, s, b_u
    if off_deg <= -w:
        r, s = _rise(-off_deg, model.below_deg, model.below_v)
        return b_l - r, s, b_l
    if off_deg >= 0.0:
        r, _ = _rise(w, model.above_deg, model.above_v)
        return (b_u + r) * off_deg / w, (b_u + r) / w, b_u * off_deg / w
    r, _ = _rise(w, model.below_deg, model.below_v)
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
    model: PackedModel,
) -> tuple[float, float]:
    """Model-inverse voltage along the trajectory, and its preload part [V]."""
    om, al, je = v_deg_s * DEG, a_deg_s2 * DEG, j_deg_s3 * DEG
    i_d, slope, pre, d, fric, s = _demand(p_deg, om, al, dz, b_u, b_l, model)
    km, r, v0 = model.p[M_KM], model.p[M_R], model.p[M_V0]
    ds = (1.0 - s * s) / v0 * al
    # the demand's rate; the spring's part: slope [V/deg] · θ' [deg/s] / R
    di_d = (model.p[M_J] * je + d * al) / km + (slope * v_deg_s + fric * ds) / r
    return model.p[M_L] * di_d + r * i_d + km * om, pre


@njit(cache=True, inline="always")
def _demand(
    p_deg: float,
    om: float,
    al: float,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
) -> tuple[float, float, float, float, float, float]:
    """Current demand [A] at a trajectory point (speed [rad/s], acceleration [rad/s²]),
    and what its rate needs: the spring's slope [V/deg], the preload part [V], the side's
    damping and friction, and the friction's smoothed sign."""
    vs, slope, pre = spring_voltage(p_deg - dz, b_u, b_l, model)
    above = p_deg >= dz
    d = model.p[M_DU] if above else model.p[M_DL]
    fric = model.p[M_FU] if above else model.p[M_FL]
    s = math.tanh(om / model.p[M_V0])
    i_d = (model.p[M_J] * al + d * om) / model.p[M_KM] + (vs + fric * s) / model.p[M_R]
    return i_d, slope, pre, d, fric, s


@njit(cache=True)
def current_demand(
    p_deg: float,
    v_deg_s: float,
    a_deg_s2: float,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
) -> float:
    """Armature current that moves the ideal plate on the trajectory point [A]."""
    return _demand(p_deg, v_deg_s * DEG, a_deg_s2 * DEG, dz, b_u, b_l, model)[0]


@njit(cache=True)
def feedforward_step(
    x0: np.ndarray,
    x1: np.ndarray,
    h_s: float,
    dz: float,
    b_u: float,
    b_l: float,
    model: PackedModel,
) -> float:
    """The sample's voltage that takes the armature current from the demand at the
    trajectory point ``x0`` to that at the next point ``x1`` (the armature's exact ZOH
    step with the back-EMF of the mean speed), so a fast change of the demand, as when
    the trajectory crosses the overlap band within a sample, is not lost between samples.
    """
    i0 = current_demand(x0[0], x0[1], x0[2], dz, b_u, b_l, model)
    i1 = current_demand(x1[0], x1[1], x1[2], dz, b_u, b_l, model)
    r = model.p[M_R]
    a = math.exp(-r * h_s / model.p[M_L])
    emf = model.p[M_KM] * 0.5 * (x0[1] + x1[1]) * DEG
    return r * (i1 - a * i0) / (1.0 - a) + emf
