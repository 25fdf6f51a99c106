"""Loop analysis of a plant with a two-degree-of-freedom controller.

The controller is a discrete LTI system with inputs ``[r, y]`` and output ``u``;
the feedback part is ``u = −C_y(z)·y`` (negative-feedback convention). The loop
is opened at the plant input: L(z) = C_y(z)·P(z). For a SISO loop this is the
same scalar as the loop opened at the plant output, P(z)·C_y(z).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from core.design.model import DesignError, DiscreteModel, FloatArray, evaluate_ss, frozen_array

ComplexArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class ControllerSS:
    """A discrete controller ξ⁺ = A ξ + B [r; y], u = C ξ + D [r; y].

    Attributes
    ----------
    A : ndarray, shape (m, m)
    B : ndarray, shape (m, 2)
        Column 0 is the reference r (degrees), column 1 the measurement y (degrees).
    C : ndarray, shape (1, m)
    D : ndarray, shape (1, 2)
        Output u in volts.
    h_s : float
        Sample period in seconds.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    h_s: float

    def __post_init__(self) -> None:
        m = np.asarray(self.A).shape[0]
        object.__setattr__(self, "A", frozen_array(self.A, "controller A", (m, m)))
        object.__setattr__(self, "B", frozen_array(self.B, "controller B", (m, 2)))
        object.__setattr__(self, "C", frozen_array(self.C, "controller C", (1, m)))
        object.__setattr__(self, "D", frozen_array(self.D, "controller D", (1, 2)))

    def feedback_response(self, frequencies_rad_s: ArrayLike) -> ComplexArray:
        """C_y(e^{iωh}) with u = −C_y·y (the sign of the y channel flipped), shape (m,)."""
        return -evaluate_ss(
            self.A, self.B[:, 1:2], self.C, self.D[:, 1:2], self.h_s, frequencies_rad_s
        )

    def reference_response(self, frequencies_rad_s: ArrayLike) -> ComplexArray:
        """C_r(e^{iωh}), the transfer from r to u, shape (m,)."""
        return evaluate_ss(
            self.A, self.B[:, 0:1], self.C, self.D[:, 0:1], self.h_s, frequencies_rad_s
        )


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """Loop frequency-response data ready for Bode and Nyquist plots.

    Attributes
    ----------
    frequencies_rad_s : ndarray, shape (m,)
    loop : ndarray of complex, shape (m,)
        L = C_y·P, loop opened at the plant input.
    sensitivity : ndarray of complex, shape (m,)
        S = 1/(1 + L).
    complementary : ndarray of complex, shape (m,)
        T = L/(1 + L).
    plant : ndarray of complex, shape (m,)
        P.
    controller : ndarray of complex, shape (m,)
        C_y (feedback part).
    reference_to_output : ndarray of complex, shape (m,)
        y/r = P·C_r/(1 + L), the closed-loop response to the reference.
    """

    frequencies_rad_s: FloatArray
    loop: ComplexArray
    sensitivity: ComplexArray
    complementary: ComplexArray
    plant: ComplexArray
    controller: ComplexArray
    reference_to_output: ComplexArray


@dataclass(frozen=True, eq=False)
class LoopMargins:
    """Classical robustness figures of the loop L = C_y·P.

    Attributes
    ----------
    gain_margin_db : float
        Smallest gain *increase* that destabilises the loop, in dB (inf if none).
    gain_margin_rad_s : float
        Phase-crossover frequency of that margin (nan if none).
    lower_gain_margin_db : float
        Largest gain *decrease* that destabilises (negative dB), -inf if none.
    phase_margin_deg : float
        Smallest phase margin over all gain crossovers, degrees (inf if none).
    crossover_rad_s : float
        Gain-crossover frequency of that phase margin (nan if none).
    bandwidth_rad_s : float
        First frequency where |T| falls 3 dB below its low-frequency value.
    reference_bandwidth_rad_s : float
        Same for the reference-to-output response y/r.
    peak_sensitivity_db : float
        max |S| in dB (1/Ms is the modulus margin).
    peak_complementary_db : float
        max |T| in dB.
    """

    gain_margin_db: float
    gain_margin_rad_s: float
    lower_gain_margin_db: float
    phase_margin_deg: float
    crossover_rad_s: float
    bandwidth_rad_s: float
    reference_bandwidth_rad_s: float
    peak_sensitivity_db: float
    peak_complementary_db: float


def default_frequencies(h_s: float, n: int = 3000, low_rad_s: float = 0.1) -> FloatArray:
    """Log-spaced grid from ``low_rad_s`` up to just below the Nyquist frequency π/h (rad/s)."""
    return np.logspace(np.log10(low_rad_s), np.log10(0.9999 * np.pi / h_s), n)


def frequency_response(
    model: DiscreteModel, controller: ControllerSS, frequencies_rad_s: ArrayLike | None = None
) -> FrequencyResponse:
    """Compute P, C_y, L, S, T and y/r on a frequency grid (rad/s)."""
    if frequencies_rad_s is None:
        w = default_frequencies(model.h_s)
    else:
        w = np.asarray(frequencies_rad_s, dtype=float)
    p = model.frequency_response(w)
    cy = controller.feedback_response(w)
    cr = controller.reference_response(w)
    loop = cy * p
    s = 1.0 / (1.0 + loop)
    return FrequencyResponse(
        frequencies_rad_s=frozen_array(w, "frequencies_rad_s"),
        loop=loop,
        sensitivity=s,
        complementary=loop * s,
        plant=p,
        controller=cy,
        reference_to_output=p * cr * s,
    )


def _roots_on_grid(f_vals: FloatArray, w: FloatArray, f: object) -> list[float]:
    """Refine the sign changes of ``f_vals`` on grid ``w`` with Brent's method."""
    out: list[float] = []
    sign = np.sign(f_vals)
    for i in np.nonzero(sign[:-1] * sign[1:] < 0)[0]:
        out.append(float(brentq(f, w[i], w[i + 1], xtol=1e-10, rtol=1e-12)))  # type: ignore[arg-type]
    return out


def _first_drop(mag: FloatArray, w: FloatArray, f: object, ref: float) -> float:
    level = ref / np.sqrt(2.0)
    below = np.nonzero(mag < level)[0]
    if below.size == 0:
        return float("inf")
    i = int(below[0])
    if i == 0:
        return float(w[0])
    return float(brentq(f, w[i - 1], w[i], xtol=1e-10, rtol=1e-12))  # type: ignore[arg-type]


def loop_margins(
    model: DiscreteModel, controller: ControllerSS, frequencies_rad_s: ArrayLike | None = None
) -> LoopMargins:
    """Gain and phase margins, bandwidths and peaks of the loop (see :class:`LoopMargins`).

    Crossings are located on a dense log grid up to the Nyquist frequency (plus the
    point z = −1 itself) and refined with Brent's method on the exact response.
    """
    w = (
        default_frequencies(model.h_s)
        if frequencies_rad_s is None
        else np.asarray(frequencies_rad_s, dtype=float)
    )
    fr = frequency_response(model, controller, w)

    def loop_at(x: float) -> complex:
        return complex(controller.feedback_response([x])[0] * model.frequency_response([x])[0])

    # gain crossovers |L| = 1 -> phase margins
    pms: list[tuple[float, float]] = []
    for wc in _roots_on_grid(np.log(np.abs(fr.loop)), w, lambda x: np.log(abs(loop_at(x)))):
        pms.append((float(np.degrees(np.angle(-loop_at(wc)))), wc))
    # phase crossovers Im L = 0 with Re L < 0 -> gain margins
    crossings: list[tuple[float, float]] = []
    for wp in _roots_on_grid(fr.loop.imag, w, lambda x: loop_at(x).imag):
        val = loop_at(wp).real
        if val < 0:
            crossings.append((-1.0 / val, wp))
    w_nyq = np.pi / model.h_s
    l_nyq = loop_at(w_nyq).real
    if l_nyq < 0:
        crossings.append((-1.0 / l_nyq, w_nyq))
    upper = [c for c in crossings if c[0] > 1.0]
    lower = [c for c in crossings if c[0] < 1.0]
    gm, gm_w = min(upper) if upper else (float("inf"), float("nan"))
    lgm = max(lower)[0] if lower else 0.0
    pm, pm_w = min(pms) if pms else (float("inf"), float("nan"))

    t_mag = np.abs(fr.complementary)
    ry_mag = np.abs(fr.reference_to_output)

    def t_at(x: float) -> float:
        lx = loop_at(x)
        return abs(lx / (1.0 + lx))

    def ry_at(x: float) -> float:
        p = model.frequency_response([x])[0]
        cr = controller.reference_response([x])[0]
        return abs(p * cr / (1.0 + loop_at(x)))

    bw = _first_drop(t_mag, w, lambda x: t_at(x) - t_mag[0] / np.sqrt(2.0), float(t_mag[0]))
    rbw = _first_drop(ry_mag, w, lambda x: ry_at(x) - ry_mag[0] / np.sqrt(2.0), float(ry_mag[0]))
    return LoopMargins(
        gain_margin_db=float(20 * np.log10(gm)),
        gain_margin_rad_s=float(gm_w),
        lower_gain_margin_db=float(20 * np.log10(lgm)) if lgm > 0 else float("-inf"),
        phase_margin_deg=float(pm),
        crossover_rad_s=float(pm_w),
        bandwidth_rad_s=bw,
        reference_bandwidth_rad_s=rbw,
        peak_sensitivity_db=float(20 * np.log10(np.max(np.abs(fr.sensitivity)))),
        peak_complementary_db=float(20 * np.log10(np.max(t_mag))),
    )


@dataclass(frozen=True, eq=False)
class LoopSimulation:
    """Samples of a simulated linear loop, all shape (N,).

    Attributes
    ----------
    t_s : ndarray
        Sample times in seconds.
    r : ndarray
        Reference (degrees).
    y : ndarray
        Plant output (degrees).
    u : ndarray
        Controller output (volts).
    """

    t_s: FloatArray
    r: FloatArray
    y: FloatArray
    u: FloatArray


def simulate_loop(
    model: DiscreteModel,
    controller: ControllerSS,
    reference: ArrayLike,
    input_disturbance: ArrayLike | None = None,
) -> LoopSimulation:
    """Simulate the linear loop from zero initial state.

    Parameters
    ----------
    model : DiscreteModel
        The plant; the disturbance adds to its input: x⁺ = A x + B (u + d).
    controller : ControllerSS
        Must be strictly proper in y when the plant has D ≠ 0.
    reference : array_like, shape (N,)
        Reference samples r_k (degrees).
    input_disturbance : array_like, shape (N,), optional
        Input disturbance d_k (volts).

    Returns
    -------
    LoopSimulation
    """
    r = np.asarray(reference, dtype=float).ravel()
    d = (
        np.zeros_like(r)
        if input_disturbance is None
        else np.asarray(input_disturbance, dtype=float).ravel()
    )
    if d.shape != r.shape:
        raise DesignError(f"input_disturbance shape {d.shape} differs from reference {r.shape}")
    dp = float(model.D[0, 0])
    dy = float(controller.D[0, 1])
    if dp != 0.0 and dy != 0.0:
        raise DesignError("algebraic loop: plant D and controller D_y are both non-zero")
    x = np.zeros(model.n_states)
    xi = np.zeros(controller.A.shape[0])
    y = np.empty_like(r)
    u = np.empty_like(r)
    a, b, c = model.A, model.B[:, 0], model.C[0]
    ac, bc, cc, dc = controller.A, controller.B, controller.C[0], controller.D[0]
    for k in range(r.size):
        y_free = float(c @ x)
        if dp == 0.0:
            y[k] = y_free
            u[k] = float(cc @ xi) + dc[0] * r[k] + dc[1] * y[k]
        else:
            u[k] = float(cc @ xi) + dc[0] * r[k]
            y[k] = y_free + dp * u[k]
        xi = ac @ xi + bc[:, 0] * r[k] + bc[:, 1] * y[k]
        x = a @ x + b * (u[k] + d[k])
    return LoopSimulation(t_s=np.arange(r.size, dtype=np.float64) * model.h_s, r=r, y=y, u=u)
