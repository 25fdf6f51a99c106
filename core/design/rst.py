"""RST controllers: pole placement by the Diophantine equation, and LQG → RST conversion.

Polynomials are coefficient arrays in *descending* powers of z (the forward shift q),
as numpy's ``polymul``/``polyval`` use. The control law is (thesis eq. 6.1)

    R(q) u(k) = T(q) r(k) − S(q) y(k),

with R monic of degree n and deg S, deg T ≤ n (causal). The difference equation run
by :func:`simulate_rst_loop` is that law shifted back n samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from core.design.loop import ControllerSS, LoopSimulation
from core.design.model import DesignError, DiscreteModel, FloatArray, frozen_array


def _poly(value: ArrayLike, name: str) -> FloatArray:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise DesignError(f"{name} must be a non-empty finite coefficient vector, got {value!r}")
    nz = np.nonzero(arr)[0]
    if nz.size == 0:
        raise DesignError(f"{name} is the zero polynomial")
    return arr[nz[0] :]


@dataclass(frozen=True, eq=False)
class RstController:
    """R u = T r − S y, coefficients in descending powers of q.

    Attributes
    ----------
    R : ndarray, shape (n+1,)
        Monic, degree n.
    S : ndarray, shape (n+1,)
        Padded with leading zeros to the length of R (V/deg).
    T : ndarray, shape (n+1,)
        Padded likewise (V/deg).
    h_s : float
        Sample period in seconds.
    """

    R: FloatArray
    S: FloatArray
    T: FloatArray
    h_s: float

    def __post_init__(self) -> None:
        r = _poly(self.R, "R")
        r = r / r[0]
        n1 = r.size
        out = {}
        for name in ("S", "T"):
            p = _poly(getattr(self, name), name) / float(_poly(self.R, "R")[0])
            if p.size > n1:
                raise DesignError(f"{name} has degree {p.size - 1} > deg R = {n1 - 1}: not causal")
            out[name] = np.concatenate([np.zeros(n1 - p.size), p])
        object.__setattr__(self, "R", frozen_array(r, "R"))
        object.__setattr__(self, "S", frozen_array(out["S"], "S"))
        object.__setattr__(self, "T", frozen_array(out["T"], "T"))

    @property
    def degree(self) -> int:
        """Degree n of R."""
        return int(self.R.size - 1)

    def to_controller_ss(self) -> ControllerSS:
        """Observable-canonical realisation with inputs [r, y] and output u."""
        n = self.degree
        if n == 0:
            return ControllerSS(
                A=np.zeros((0, 0)),
                B=np.zeros((0, 2)),
                C=np.zeros((1, 0)),
                D=np.array([[self.T[0], -self.S[0]]]),
                h_s=self.h_s,
            )
        a = np.zeros((n, n))
        a[:, 0] = -self.R[1:]
        a[: n - 1, 1:] = np.eye(n - 1)
        b = np.zeros((n, 2))
        d = np.zeros((1, 2))
        for j, num in enumerate((self.T, -self.S)):
            b[:, j] = num[1:] - num[0] * self.R[1:]
            d[0, j] = num[0]
        c = np.zeros((1, n))
        c[0, 0] = 1.0
        return ControllerSS(A=a, B=b, C=c, D=d, h_s=self.h_s)


def model_polynomials(model: DiscreteModel) -> tuple[FloatArray, FloatArray]:
    """Plant denominator A (monic, degree n) and numerator B (leading zeros removed)."""
    num, den = signal.ss2tf(model.A, model.B, model.C, model.D)
    b = np.asarray(num, dtype=float).ravel()
    b[np.abs(b) < 1e-14 * max(1.0, float(np.max(np.abs(b))))] = 0.0
    return _poly(den, "A"), _poly(b, "B")


def poles_from_continuous(poles_rad_s: ArrayLike, h_s: float) -> FloatArray:
    """Monic polynomial with roots z = exp(s·h) for continuous poles s (rad/s, Re s < 0)."""
    s = np.atleast_1d(np.asarray(poles_rad_s, dtype=complex))
    return np.real_if_close(np.poly(np.exp(s * h_s)), tol=1e6).astype(float)


def notch_polynomial(frequency_rad_s: float, h_s: float, radius: float = 1.0) -> FloatArray:
    """z² − 2ρ cos(ω₀h) z + ρ²: a factor of S that zeros the feedback near ω₀ (rad/s)."""
    if not 0.0 < frequency_rad_s < np.pi / h_s:
        raise DesignError(f"notch frequency {frequency_rad_s} rad/s is outside (0, π/h)")
    if not 0.0 < radius <= 1.0:
        raise DesignError(f"notch radius {radius} must be in (0, 1]")
    return np.array([1.0, -2.0 * radius * np.cos(frequency_rad_s * h_s), radius**2])


def solve_diophantine(
    a: ArrayLike,
    b: ArrayLike,
    a_cl: ArrayLike,
    r_factor: ArrayLike = (1.0,),
    s_factor: ArrayLike = (1.0,),
) -> tuple[FloatArray, FloatArray]:
    """Solve A·R + B·S = A_cl with fixed factors R = R_f·R', S = S_f·S' (eqs. 6.3–6.4).

    The minimum-degree solution deg S' = deg(A·R_f) − 1, deg R' = deg A_cl − deg(A·R_f)
    makes the Sylvester system square; it is solved with numpy.

    Parameters
    ----------
    a, b : array_like
        Plant denominator and numerator.
    a_cl : array_like
        Desired closed-loop polynomial A_o·A_m.
    r_factor, s_factor : array_like
        Fixed factors, e.g. (1, −1) for an integrator in R, a notch in S.

    Returns
    -------
    R, S : ndarray
        Controller polynomials (R has the leading coefficient of A_cl / A).
    """
    ap, bp, acl = _poly(a, "A"), _poly(b, "B"), _poly(a_cl, "A_cl")
    rf, sf = _poly(r_factor, "r_factor"), _poly(s_factor, "s_factor")
    a1, b1 = np.polymul(ap, rf), np.polymul(bp, sf)
    na, ncl = a1.size - 1, acl.size - 1
    if b1.size - 1 > na:
        raise DesignError(f"deg B·S_f = {b1.size - 1} exceeds deg A·R_f = {na}")
    nr, ns = ncl - na, na - 1
    if nr < 0:
        raise DesignError(f"deg A_cl = {ncl} is below deg A·R_f = {na}: give more poles")
    cols = []
    for base, deg in ((a1, nr), (b1, ns)):
        for i in range(deg + 1):
            unit = np.zeros(deg + 1 - i)
            unit[0] = 1.0
            col = np.polymul(base, unit)
            cols.append(np.concatenate([np.zeros(ncl + 1 - col.size), col]))
    m = np.column_stack(cols)
    if np.linalg.cond(m) > 1e14:
        raise DesignError("the Sylvester matrix is singular: A·R_f and B·S_f share a factor")
    x = np.linalg.solve(m, acl)
    r1, s1 = x[: nr + 1], x[nr + 1 :]
    return np.asarray(np.polymul(rf, r1), dtype=np.float64), np.asarray(
        np.polymul(sf, s1), dtype=np.float64
    )


def design_rst(
    model: DiscreteModel,
    observer_poly: ArrayLike,
    model_poly: ArrayLike,
    integrator: bool = True,
    s_factor: ArrayLike | None = None,
) -> RstController:
    """Pole-placement RST design (thesis §6.2).

    Parameters
    ----------
    model : DiscreteModel
    observer_poly : array_like
        A_o(z), monic (e.g. from :func:`poles_from_continuous`).
    model_poly : array_like
        A_m(z), monic.
    integrator : bool
        Include the factor (z − 1) in R.
    s_factor : array_like, optional
        Fixed factor in S (e.g. :func:`notch_polynomial`).

    Returns
    -------
    RstController
        With T = t0·A_o and t0 = A_m(1)/B(1), so the closed loop B·T/(A_o·A_m) =
        t0·B/A_m has unit static gain. (The thesis' eq. 6.6 prints A_c(1)/B(1);
        with T = t0·A_o that would be wrong by the factor A_o(1).)
    """
    a, b = model_polynomials(model)
    ao, am = _poly(observer_poly, "A_o"), _poly(model_poly, "A_m")
    rf = np.array([1.0, -1.0]) if integrator else np.array([1.0])
    sf = np.array([1.0]) if s_factor is None else _poly(s_factor, "s_factor")
    r, s = solve_diophantine(a, b, np.polymul(ao, am), rf, sf)
    if np.trim_zeros(s, "f").size > r.size:
        raise DesignError(
            f"deg S = {np.trim_zeros(s, 'f').size - 1} > deg R = {r.size - 1}: the controller "
            "is not causal; add observer poles"
        )
    b1 = float(np.polyval(b, 1.0))
    if abs(b1) < 1e-14:
        raise DesignError("B(1) = 0: the plant has no static gain, t0 is undefined")
    t0 = float(np.polyval(am, 1.0)) / b1
    return RstController(R=r, S=s, T=t0 * ao, h_s=model.h_s)


def lqg_to_rst(controller: ControllerSS) -> RstController:
    """Polynomial form of a state-space controller with inputs [r, y] (like Matlab lqgd).

    R = det(qI − A), T = C adj(qI − A) B_r + D_r R, S = −(C adj(qI − A) B_y + D_y R), so
    u = (T r − S y)/R is the same transfer function as the state-space controller.
    """
    out = []
    den = None
    for j in range(2):
        num, den = signal.ss2tf(controller.A, controller.B, controller.C, controller.D, input=j)
        out.append(np.asarray(num, dtype=float).ravel())
    assert den is not None
    return RstController(R=den, S=-out[1], T=out[0], h_s=controller.h_s)


def simulate_rst_loop(
    model: DiscreteModel,
    rst: RstController,
    reference: ArrayLike,
    input_disturbance: ArrayLike | None = None,
) -> LoopSimulation:
    """Run the difference equation R u = T r − S y against the linear plant from rest.

    Parameters
    ----------
    model : DiscreteModel
        Plant; the disturbance adds to its input.
    rst : RstController
    reference : array_like, shape (N,)
        r_k in degrees.
    input_disturbance : array_like, shape (N,), optional
        d_k in volts.
    """
    r = np.asarray(reference, dtype=float).ravel()
    d = (
        np.zeros_like(r)
        if input_disturbance is None
        else np.asarray(input_disturbance, dtype=float).ravel()
    )
    if d.shape != r.shape:
        raise DesignError(f"input_disturbance shape {d.shape} differs from reference {r.shape}")
    if model.D[0, 0] != 0.0 and rst.S[0] != 0.0:
        raise DesignError("algebraic loop: plant D and S[0] are both non-zero")
    n = rst.degree
    x = np.zeros(model.n_states)
    y = np.zeros(r.size)
    u = np.zeros(r.size)
    for k in range(r.size):
        acc = 0.0
        for i in range(1, n + 1):
            if k - i >= 0:
                acc += -rst.R[i] * u[k - i] + rst.T[i] * r[k - i] - rst.S[i] * y[k - i]
        y_free = float(model.C[0] @ x)
        if model.D[0, 0] == 0.0:
            y[k] = y_free
            u[k] = acc + rst.T[0] * r[k] - rst.S[0] * y[k]
        else:
            u[k] = acc + rst.T[0] * r[k]
            y[k] = y_free + model.D[0, 0] * u[k]
        x = model.A @ x + model.B[:, 0] * (u[k] + d[k])
    return LoopSimulation(t_s=np.arange(r.size, dtype=np.float64) * model.h_s, r=r, y=y, u=u)
