"""Discrete-time single-input single-output plant models used by the design tools."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class DesignError(ValueError):
    """A design input or result is invalid; the message names the bad value."""


def frozen_array(value: ArrayLike, name: str, shape: tuple[int, ...] | None = None) -> FloatArray:
    """Return a read-only float copy of ``value``, checking finiteness and shape.

    Parameters
    ----------
    value : array_like
        The data.
    name : str
        Name used in error messages.
    shape : tuple of int, optional
        Required shape.

    Returns
    -------
    ndarray of float64
        A read-only copy.
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{name} is not a numeric array: {value!r}") from exc
    if shape is not None:
        if arr.size == int(np.prod(shape)) and arr.ndim <= len(shape) and arr.shape != shape:
            # scalars and flat vectors given for a (1, 1), (n, 1) or (1, n) shape
            if arr.ndim < 2:
                arr = arr.reshape(shape)
        if arr.shape != shape:
            raise DesignError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DesignError(f"{name} contains non-finite values: {arr.tolist()}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class DiscreteModel:
    """A discrete-time SISO state-space model x⁺ = A x + B u, y = C x + D u.

    Attributes
    ----------
    A : ndarray, shape (n, n)
        State matrix Φ.
    B : ndarray, shape (n, 1)
        Input matrix Γ (input in volts).
    C : ndarray, shape (1, n)
        Output matrix (output in degrees).
    D : ndarray, shape (1, 1)
        Direct feed-through (normally 0).
    h_s : float
        Sample period in seconds.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    h_s: float

    def __post_init__(self) -> None:
        a = np.asarray(self.A, dtype=np.float64)
        if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
            raise DesignError(f"A must be a non-empty square matrix, got shape {a.shape}")
        n = a.shape[0]
        object.__setattr__(self, "A", frozen_array(a, "A", (n, n)))
        object.__setattr__(self, "B", frozen_array(self.B, "B", (n, 1)))
        object.__setattr__(self, "C", frozen_array(self.C, "C", (1, n)))
        object.__setattr__(self, "D", frozen_array(self.D, "D", (1, 1)))
        h = float(self.h_s)
        if not np.isfinite(h) or h <= 0.0:
            raise DesignError(f"h_s must be a positive sample period in seconds, got {self.h_s!r}")
        object.__setattr__(self, "h_s", h)

    @property
    def n_states(self) -> int:
        """Number of plant states n."""
        return int(self.A.shape[0])

    def dc_gain(self) -> float:
        """Static gain y/u (output unit per volt); inf if the model has a pole at z = 1."""
        n = self.n_states
        m = np.eye(n) - self.A
        if abs(np.linalg.det(m)) < 1e-14:
            return float("inf")
        return float((self.C @ np.linalg.solve(m, self.B) + self.D)[0, 0])

    def frequency_response(self, frequencies_rad_s: ArrayLike) -> NDArray[np.complex128]:
        """Complex response G(e^{iωh}) at the given frequencies (rad/s), shape (m,)."""
        return evaluate_ss(self.A, self.B, self.C, self.D, self.h_s, frequencies_rad_s)


def make_model(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike = 0.0, h_s: float = 1e-3
) -> DiscreteModel:
    """Build a :class:`DiscreteModel`, accepting flat vectors for B and C."""
    return DiscreteModel(
        A=np.asarray(A, dtype=float),
        B=np.asarray(B, dtype=float),
        C=np.asarray(C, dtype=float),
        D=np.asarray(D, dtype=float),
        h_s=h_s,
    )


def evaluate_ss(
    A: Any, B: Any, C: Any, D: Any, h_s: float, frequencies_rad_s: ArrayLike
) -> NDArray[np.complex128]:
    """Evaluate a SISO discrete transfer function C (zI − A)⁻¹ B + D on z = e^{iωh}.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices, shapes (n, n), (n, 1), (1, n), (1, 1).
    h_s : float
        Sample period in seconds.
    frequencies_rad_s : array_like, shape (m,)
        Frequencies in rad/s.

    Returns
    -------
    ndarray of complex, shape (m,)
    """
    a = np.asarray(A, dtype=float)
    b = np.asarray(B, dtype=float).reshape(-1, 1)
    c = np.asarray(C, dtype=float).reshape(1, -1)
    d = float(np.asarray(D, dtype=float).reshape(-1)[0])
    w = np.atleast_1d(np.asarray(frequencies_rad_s, dtype=float))
    # one batched solve of (zI − A) x = B over the grid (the same LAPACK solve per z)
    z = np.exp(1j * w.ravel() * h_s)
    pencil = z[:, None, None] * np.eye(a.shape[0]) - a
    x = np.linalg.solve(pencil, np.broadcast_to(b, (z.size, *b.shape)))
    return ((c @ x)[:, 0, 0] + d).reshape(w.shape)
