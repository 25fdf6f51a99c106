"""What the trajectory law's feed-forward knows of the plant, and how it is fitted.

:class:`InverseModel` holds the physical parameters the feed-forward inverts (motor,
inertia, damping, kinetic friction and the springs' rise beyond the dead-zone edges, in
motor volts); it comes from a unit's own physics (:meth:`InverseModel.from_unit`) or is
fitted by least squares to identified ZOH models (:meth:`InverseModel.fit_to_models`).
:meth:`InverseModel.pack` lays it out for the compiled kernels
(:mod:`core.control.feedforward`), which index the parameter vector by ``M_*``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg

from core.plant.params import DEG, UnitParams

# inverse-model parameter vector (M_DECAY: the armature current's decay over one sample,
# set by the law from the sample time and kept with the resistance it follows)
M_J, M_KM, M_R, M_L, M_DU, M_DL, M_FU, M_FL, M_BAND, M_V0, M_DECAY = range(11)
N_MODEL = 11


class PackedModel(NamedTuple):
    """The inverse model as the compiled kernels read it (one argument, fields by name):
    the parameter vector indexed by ``M_*`` and the spring maps' rise beyond each edge
    (offset [deg] → volts [V], as :class:`InverseModel`'s ``rise_*``)."""

    p: np.ndarray
    above_deg: np.ndarray
    above_v: np.ndarray
    below_deg: np.ndarray
    below_v: np.ndarray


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
        """The physics of a unit record (its spring maps, motor, damping and kinetic
        friction): for the unit type's data sheet and for the simulator's labelled
        comparisons (``--physics truth``). A law that drives a unit takes its model from
        the parameter set instead (:func:`core.control.spec.physical_model_from_content`)."""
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
        from scipy.optimize import least_squares

        w = (
            np.logspace(np.log10(5.0), np.log10(300.0), 40)
            if frequencies_rad_s is None
            else np.asarray(frequencies_rad_s, dtype=float)
        )
        z = np.exp(1j * w * h_s)

        targets = []
        for model in (above, below):
            a, b, c = (np.asarray(x, dtype=float) for x in model)
            targets.append(_response(a, b, c, z))
        x0 = np.log(_physical_guess(start))

        def residual(x: np.ndarray) -> np.ndarray:
            j, km, ka, da, kb, db = np.exp(x)
            out = []
            for g, (k, d) in zip(targets, ((ka, da), (kb, db)), strict=True):
                pa, pb, pc = _physical_model(j, km, k, d, resistance_ohm, inductance_h, h_s)
                ratio = np.log(_response(pa, pb, pc, z) / g)
                out.extend([ratio.real, ratio.imag])
            return np.concatenate(out)

        fit = least_squares(residual, x0, method="lm")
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

    def at_resistance_ratio(self, ratio: float) -> InverseModel:
        """The model with the armature resistance ``ratio`` times its own: every quantity
        in motor volts (the static maps' rise, the kinetic friction) scales with it, the
        torques they stand for do not."""
        from dataclasses import replace

        return replace(
            self,
            resistance_ohm=self.resistance_ohm * ratio,
            friction_above_v=self.friction_above_v * ratio,
            friction_below_v=self.friction_below_v * ratio,
            rise_above_v=tuple(v * ratio for v in self.rise_above_v),
            rise_below_v=tuple(v * ratio for v in self.rise_below_v),
        )

    def pack(self, h_s: float | None = None) -> PackedModel:
        """The model laid out for the kernels.

        With the sample time ``h_s``, ``M_DECAY`` is the armature current's decay over a
        sample at standstill (``e^(-R h / L)``); otherwise 0.
        """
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
        if h_s is not None:
            p[M_DECAY] = math.exp(-self.resistance_ohm * h_s / self.inductance_h)
        arr = [np.asarray(x, dtype=np.float64) for x in (
            self.rise_above_deg, self.rise_above_v, self.rise_below_deg, self.rise_below_v
        )]  # fmt: skip
        return PackedModel(p, arr[0], arr[1], arr[2], arr[3])


def _response(A: np.ndarray, B: np.ndarray, C: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The discrete model's frequency response at the points ``z`` of the unit circle."""
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(zk * np.eye(n) - A, B)).item() for zk in z])


def _physical_model(
    j: float, km: float, k: float, d: float, r: float, inductance_h: float, h_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ZOH model ``(A, B, C)`` [deg/V] of plate (inertia ``j``, stiffness ``k``, damping
    ``d``) and armature (``km``, ``r``, ``inductance_h``), states ``[θ, ω, i]``."""
    a = np.array(
        [
            [0.0, 1.0, 0.0],
            [-k / j, -d / j, km / j],
            [0.0, -km / inductance_h, -r / inductance_h],
        ]
    )
    big = np.zeros((4, 4))
    big[:3, :3] = a * h_s
    big[2, 3] = h_s / inductance_h
    e = scipy.linalg.expm(big)
    c = np.array([[1.0 / DEG, 0.0, 0.0]])
    return e[:3, :3], e[:3, 3:], c


def _physical_guess(s0: InverseModel) -> list[float]:
    """The fit's starting point ``[J, Km, K above, D above, K below, D below]`` from a
    model's parameters (the stiffness from its first rise segment)."""
    k_a0 = s0.rise_above_v[1] / s0.rise_above_deg[1] / DEG * s0.torque_constant_nm_per_a
    k_a0 /= s0.resistance_ohm
    k_b0 = s0.rise_below_v[1] / s0.rise_below_deg[1] / DEG * s0.torque_constant_nm_per_a
    k_b0 /= s0.resistance_ohm
    return [s0.inertia_kgm2, s0.torque_constant_nm_per_a, k_a0,
            s0.damping_above_nms, k_b0, s0.damping_below_nms]  # fmt: skip
