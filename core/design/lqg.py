"""LQG design with integral action and an input-disturbance Kalman predictor (thesis §6.3, §9.4).

Sign conventions (explicit because the thesis prints two versions):

* Integrator state: x_i(k+1) = x_i(k) + h·(r(k) − y(k)), i.e. the extended system
  of thesis eq. 6.13, Φe = [[Φ, 0], [−h·C, 1]], Γe = [Γ; −h·D], with the reference
  entering as Γr = [0; h]. (Appendix A prints the row as [C 1]; eq. 6.13's −h·C
  is used here: it makes x_i the integral of the control error in degree·seconds.)
* State feedback: u = −L·[x; x_i] (thesis eq. 6.10), L of shape (1, n+1).
* Observer (thesis eq. 9.12), predictor form with an input-disturbance state x_e:
  x̂⁺ = Φo x̂ + Γo u + K (y − Co x̂ − D u), Φo = [[Φ, Γ], [0, 1]], Γo = [Γ; 0],
  Co = [C, 0]. K is the **predictor** gain (x̂(k+1|k)); the filter (measurement
  update) gain K_filter satisfies K = Φo·K_filter + R12·(Co P Coᵀ + R2)⁻¹.
* The disturbance estimate x_e is not fed back (the thesis uses it for dead-zone
  adaptation); the controller is u = −L_x x̂_plant − L_i x_i.
* The orthogonal-direction terms (eq. 6.14) are added: Q1 + α·q·qᵀ, R1 + α·q·qᵀ.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.design.loop import (
    ControllerSS,
    FrequencyResponse,
    LoopMargins,
    frequency_response,
    loop_margins,
)
from core.design.model import DesignError, DiscreteModel, FloatArray, frozen_array


def _weight_arrays(
    n: int,
    w1: ArrayLike,
    w2: ArrayLike,
    w12: ArrayLike | None,
    q: ArrayLike | None,
    alpha: float,
    names: tuple[str, str, str],
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]:
    a1 = np.asarray(w1, dtype=float)
    if a1.ndim == 1:
        a1 = np.diag(a1)
    m1 = frozen_array(a1, names[0], (n, n))
    m2 = frozen_array(w2, names[1], (1, 1))
    m12 = frozen_array(np.zeros(n) if w12 is None else w12, names[2], (n, 1))
    qv = frozen_array(np.zeros(n) if q is None else np.asarray(q, dtype=float).ravel(), "q", (n,))
    al = float(alpha)
    if not np.isfinite(al) or al < 0:
        raise DesignError(f"alpha must be a finite non-negative number, got {alpha!r}")
    if not np.allclose(m1, m1.T):
        raise DesignError(f"{names[0]} must be symmetric, got {m1.tolist()}")
    if m2[0, 0] <= 0:
        raise DesignError(f"{names[1]} must be positive, got {m2[0, 0]}")
    return m1, m2, m12, qv, al


@dataclass(frozen=True, eq=False)
class ControllerWeights:
    """LQ weights for the integrator-extended state [x; x_i] (n+1 states).

    Attributes
    ----------
    Q1 : ndarray, shape (n+1, n+1)
        State weight (a flat vector is taken as the diagonal).
    Q2 : ndarray, shape (1, 1)
        Input weight (1/V²).
    Q12 : ndarray, shape (n+1, 1)
        Cross weight.
    q : ndarray, shape (n+1,)
        Orthogonal direction of eq. 6.14.
    alpha : float
        Weight α on q·qᵀ.
    """

    Q1: FloatArray
    Q2: FloatArray
    Q12: FloatArray
    q: FloatArray
    alpha: float

    @classmethod
    def make(
        cls,
        Q1: ArrayLike,
        Q2: ArrayLike,
        Q12: ArrayLike | None = None,
        q: ArrayLike | None = None,
        alpha: float = 0.0,
    ) -> ControllerWeights:
        """Validate and build; the state count n+1 is taken from Q1."""
        n = np.asarray(Q1).shape[0]
        return cls(*_weight_arrays(n, Q1, Q2, Q12, q, alpha, ("Q1", "Q2", "Q12")))

    @property
    def total_Q1(self) -> FloatArray:
        """Q1 + α·q·qᵀ (eq. 6.14), exactly symmetric."""
        return np.asarray(self.Q1 + self.alpha * np.outer(self.q, self.q))


@dataclass(frozen=True, eq=False)
class ObserverWeights:
    """Kalman weights (noise covariances) for the disturbance-extended state [x; x_e].

    Attributes
    ----------
    R1 : ndarray, shape (n+1, n+1)
        Process-noise covariance acting directly on the extended state.
    R2 : ndarray, shape (1, 1)
        Measurement-noise covariance (deg²).
    R12 : ndarray, shape (n+1, 1)
        Cross covariance.
    q, alpha :
        Orthogonal-direction term added to R1.
    """

    R1: FloatArray
    R2: FloatArray
    R12: FloatArray
    q: FloatArray
    alpha: float

    @classmethod
    def make(
        cls,
        R1: ArrayLike,
        R2: ArrayLike,
        R12: ArrayLike | None = None,
        q: ArrayLike | None = None,
        alpha: float = 0.0,
    ) -> ObserverWeights:
        """Validate and build; the state count n+1 is taken from R1."""
        n = np.asarray(R1).shape[0]
        return cls(*_weight_arrays(n, R1, R2, R12, q, alpha, ("R1", "R2", "R12")))

    @property
    def total_R1(self) -> FloatArray:
        """R1 + α·q·qᵀ, exactly symmetric."""
        return np.asarray(self.R1 + self.alpha * np.outer(self.q, self.q))


@dataclass(frozen=True, eq=False)
class LqgWeights:
    """Controller and observer weights for one operating region."""

    controller: ControllerWeights
    observer: ObserverWeights


def integrator_extended(model: DiscreteModel) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Φe, Γe, Γr of eq. 6.13 (row [−h·C, 1]); shapes (n+1, n+1), (n+1, 1), (n+1, 1)."""
    n, h = model.n_states, model.h_s
    phi = np.block([[model.A, np.zeros((n, 1))], [-h * model.C, np.ones((1, 1))]])
    gam = np.vstack([model.B, -h * model.D])
    gam_r = np.zeros((n + 1, 1))
    gam_r[n, 0] = h
    return phi, gam, gam_r


def disturbance_extended(model: DiscreteModel) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Φo, Γo, Co of eq. 9.12; shapes (n+1, n+1), (n+1, 1), (1, n+1)."""
    n = model.n_states
    phi = np.block([[model.A, model.B], [np.zeros((1, n)), np.ones((1, 1))]])
    gam = np.vstack([model.B, np.zeros((1, 1))])
    c = np.hstack([model.C, np.zeros((1, 1))])
    return phi, gam, c


def _check_weight_size(model: DiscreteModel, size: int, name: str) -> None:
    if size != model.n_states + 1:
        raise DesignError(
            f"{name} is {size}×{size} but the model has {model.n_states} states "
            f"(needs {model.n_states + 1}×{model.n_states + 1})"
        )


def lqr_gain(
    model: DiscreteModel, weights: ControllerWeights
) -> tuple[FloatArray, NDArray[np.complex128]]:
    """State-feedback gain L (u = −L [x; x_i]) from python-control ``dlqr``.

    Returns
    -------
    L : ndarray, shape (1, n+1)
    poles : ndarray of complex, shape (n+1,)
        Eigenvalues of Φe − Γe L.
    """
    _check_weight_size(model, weights.Q1.shape[0], "Q1")
    phi, gam, _ = integrator_extended(model)
    try:
        gain, _, _ = control.dlqr(phi, gam, weights.total_Q1, weights.Q2, weights.Q12)
    except (control.ControlArgument, ValueError, np.linalg.LinAlgError) as exc:
        raise DesignError(f"dlqr failed for the controller weights: {exc}") from exc
    gain = np.asarray(gain, dtype=float)
    return gain, np.linalg.eigvals(phi - gam @ gain).astype(np.complex128)


def kalman_predictor_gain(
    model: DiscreteModel, weights: ObserverWeights
) -> tuple[FloatArray, FloatArray, NDArray[np.complex128]]:
    """Kalman predictor gain of the disturbance-extended model (discrete Riccati equation).

    Solves P = Φo P Φoᵀ + R1 − (Φo P Coᵀ + R12)(Co P Coᵀ + R2)⁻¹(…)ᵀ with
    python-control ``dare`` (``dlqe`` has no cross-covariance).

    Returns
    -------
    K : ndarray, shape (n+1, 1)
        Predictor gain (Φo P Coᵀ + R12)(Co P Coᵀ + R2)⁻¹.
    K_filter : ndarray, shape (n+1, 1)
        Filter gain P Coᵀ (Co P Coᵀ + R2)⁻¹ (x̂(k|k) = x̂(k|k−1) + K_filter·ε).
    poles : ndarray of complex, shape (n+1,)
        Eigenvalues of Φo − K Co.
    """
    _check_weight_size(model, weights.R1.shape[0], "R1")
    phi, _, c = disturbance_extended(model)
    try:
        p, _, kt = control.dare(phi.T, c.T, weights.total_R1, weights.R2, weights.R12)
    except (control.ControlArgument, ValueError, np.linalg.LinAlgError) as exc:
        raise DesignError(f"the observer Riccati equation failed for the weights: {exc}") from exc
    k = np.asarray(kt, dtype=float).T
    p = np.asarray(p, dtype=float)
    innov = float((c @ p @ c.T + weights.R2)[0, 0])
    k_filter = p @ c.T / innov
    return (
        k,
        np.asarray(k_filter, dtype=float),
        np.linalg.eigvals(phi - k @ c).astype(np.complex128),
    )


def lqg_controller(model: DiscreteModel, L: ArrayLike, K: ArrayLike) -> ControllerSS:
    """The LQG controller (observer + state feedback + integrator) from [r, y] to u.

    Controller state ξ = [x̂ (n), x̂_e (1), x_i (1)]:

    * u = −L_x x̂ − L_i x_i
    * x̂⁺ = Φo x̂ + Γo u + K (y − Co x̂ − D u)   (predictor, eq. 9.12)
    * x_i⁺ = x_i + h (r − y)                     (eq. 6.13)

    Parameters
    ----------
    model : DiscreteModel
    L : array_like, shape (1, n+1)
        State-feedback gain on [x; x_i].
    K : array_like, shape (n+1, 1)
        Observer predictor gain.

    Returns
    -------
    ControllerSS
        Strictly proper (D = 0): u(k) depends on y up to k−1.
    """
    n, h = model.n_states, model.h_s
    lg = frozen_array(L, "L", (1, n + 1))
    kg = frozen_array(K, "K", (n + 1, 1))
    phi_o, gam_o, c_o = disturbance_extended(model)
    # u = F ξ
    f = np.hstack([-lg[:, :n], np.zeros((1, 1)), -lg[:, n:]])
    a = np.zeros((n + 2, n + 2))
    a[: n + 1, : n + 1] = phi_o - kg @ c_o
    a[: n + 1, :] += (gam_o - kg @ model.D) @ f
    a[n + 1, n + 1] = 1.0
    b = np.zeros((n + 2, 2))
    b[: n + 1, 1:2] = kg
    b[n + 1, 0] = h
    b[n + 1, 1] = -h
    return ControllerSS(A=a, B=b, C=f, D=np.zeros((1, 2)), h_s=h)


@dataclass(frozen=True, eq=False)
class LqgGains:
    """A region's LQG gains without the loop analysis: what a running law needs (see
    :class:`LqgDesign` for the fields)."""

    model: DiscreteModel
    weights: LqgWeights
    L: FloatArray
    K: FloatArray


def lqg_gains(model: DiscreteModel, weights: LqgWeights) -> LqgGains:
    """The state-feedback and observer gains of :func:`design_lqg`, without its
    frequency responses and margins (a law's scheduled designs need none)."""
    gain, _ = lqr_gain(model, weights.controller)
    k, _, _ = kalman_predictor_gain(model, weights.observer)
    for arr in (gain, k):
        arr.setflags(write=False)
    return LqgGains(model=model, weights=weights, L=gain, K=k)


@dataclass(frozen=True, eq=False)
class LqgDesign:
    """One region's LQG design and its loop analysis.

    Attributes
    ----------
    model : DiscreteModel
        Plant (Φ, Γ, C, D, h).
    weights : LqgWeights
    L : ndarray, shape (1, n+1)
        Feedback gain, u = −L [x̂; x_i].
    K : ndarray, shape (n+1, 1)
        Kalman **predictor** gain on [x̂; x̂_e].
    K_filter : ndarray, shape (n+1, 1)
        Kalman filter (measurement-update) gain.
    closed_loop_poles : ndarray of complex, shape (n+1,)
        eig(Φe − Γe L).
    observer_poles : ndarray of complex, shape (n+1,)
        eig(Φo − K Co).
    controller : ControllerSS
        The LQG controller from [r, y] to u.
    margins : LoopMargins
    response : FrequencyResponse
    """

    model: DiscreteModel
    weights: LqgWeights
    L: FloatArray
    K: FloatArray
    K_filter: FloatArray
    closed_loop_poles: NDArray[np.complex128]
    observer_poles: NDArray[np.complex128]
    controller: ControllerSS
    margins: LoopMargins
    response: FrequencyResponse

    @property
    def gain_margin_db(self) -> float:
        """Upper gain margin of the loop, dB."""
        return self.margins.gain_margin_db

    @property
    def phase_margin_deg(self) -> float:
        """Phase margin of the loop, degrees."""
        return self.margins.phase_margin_deg

    @property
    def bandwidth_rad_s(self) -> float:
        """−3 dB bandwidth of the complementary sensitivity T, rad/s."""
        return self.margins.bandwidth_rad_s


def design_lqg(
    model: DiscreteModel, weights: LqgWeights, frequencies_rad_s: ArrayLike | None = None
) -> LqgDesign:
    """Design the LQG controller for any n-th order discrete SISO model.

    Parameters
    ----------
    model : DiscreteModel
    weights : LqgWeights
        (n+1)-state weights for controller and observer.
    frequencies_rad_s : array_like, optional
        Grid for the frequency response and margins (default: 0.1 rad/s to Nyquist).

    Returns
    -------
    LqgDesign
    """
    gain, cl_poles = lqr_gain(model, weights.controller)
    k, k_filter, obs_poles = kalman_predictor_gain(model, weights.observer)
    ctrl = lqg_controller(model, gain, k)
    margins = loop_margins(model, ctrl, frequencies_rad_s)
    response = frequency_response(model, ctrl, frequencies_rad_s)
    for arr in (gain, k, k_filter, cl_poles, obs_poles):
        arr.setflags(write=False)
    return LqgDesign(
        model=model,
        weights=weights,
        L=gain,
        K=k,
        K_filter=k_filter,
        closed_loop_poles=cl_poles,
        observer_poles=obs_poles,
        controller=ctrl,
        margins=margins,
        response=response,
    )
