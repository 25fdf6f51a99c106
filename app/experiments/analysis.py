"""Limit-cycle case on a simulated unit in lockstep, beside its describing-function prediction.

The thesis' case (§11, Fig. 51): hold the plate at 21°, step to the estimated dead-zone
position, where the compensation switches, with the estimate ``offset_deg`` away from
the true limp-home position (θ̂p = θp + offset; 0.5° on the nominal unit gives the
thesis' 21° → 18°). The edges the compensation uses are the unit's true ones at its
temperature, so the position is the only error. After the transients the angle is
recorded and its oscillation measured (:func:`core.analysis.simulated.measure_oscillation`);
the prediction uses the region the plate lives in (above the true position for a
positive offset, below for a negative one) — its design model as P and its LQG
feedback as C — and the residue about the reference (the mean of θ with integral action).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from app.experiments.lockstep import closed_loop
from core.analysis import LimitCycle, LimitCycleAnalysis, find_limit_cycles
from core.analysis.simulated import (
    CompensationResidue,
    OscillationMeasurement,
    discrete_omega,
    measure_oscillation,
    region_loop,
)
from core.control import DeadZone
from core.control.factory import make_law
from core.control.law import ControlLaw
from core.plant import UnitParams
from hardware.base import Sample
from hardware.simulated import SimulatedThrottle

COMPENSATIONS = ("hard", "soft")


@dataclass(frozen=True)
class LimitCycleCase:
    """One limit-cycle experiment's settings."""

    offset_deg: float = 0.5
    compensation: str = "hard"
    controller: str = "thesis"
    start_deg: float = 21.0
    reference_deg: float | None = None  # default: the estimated position
    temperature_c: float = 20.0
    seed: int = 0
    noise: bool = True
    hold_s: float = 0.6
    transient_s: float = 1.0
    record_s: float = 2.0

    def __post_init__(self) -> None:
        if self.compensation not in COMPENSATIONS:
            raise ValueError(
                f"compensation={self.compensation!r}: use one of {', '.join(COMPENSATIONS)}"
            )
        if self.offset_deg == 0 or not np.isfinite(self.offset_deg):
            raise ValueError(f"offset_deg={self.offset_deg!r} must be finite and nonzero")
        if abs(self.offset_deg) > 3.0:
            raise ValueError(f"offset_deg={self.offset_deg!r} must be within ±3°")
        if not -40.0 <= self.temperature_c <= 120.0:
            raise ValueError(f"temperature_c={self.temperature_c} is outside -40…120 °C")
        for name in ("hold_s", "transient_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not self.record_s >= 0.256:
            raise ValueError(f"record_s must be at least 0.256 s, got {self.record_s}")


@dataclass(frozen=True)
class LimitCycleResult:
    """Prediction, measurement and the trace."""

    case: LimitCycleCase
    unit_serial: str
    true_deg: float
    estimate_deg: float
    reference_deg: float
    region: str
    analysis: LimitCycleAnalysis
    measured: OscillationMeasurement
    t_s: np.ndarray
    angle_deg: np.ndarray
    near_band_deg: float = 0.3

    @property
    def nearest(self) -> LimitCycle | None:
        """The stable predicted cycle closest in frequency to the measured one."""
        stable = [c for c in self.analysis.cycles if c.stable] or list(self.analysis.cycles)
        if not stable:
            return None
        f = self.measured.frequency_rad_s
        return min(stable, key=lambda c: abs(np.log(c.frequency_rad_s / f)))

    def to_dict(self, *, plot_points: int = 400) -> dict[str, Any]:
        """The CLI's JSON: predictions, the simulated oscillation, plot data (decimated)."""
        data = self.analysis.to_dict()
        nyq = data["nyquist"]
        step_w = max(1, len(nyq["omega_rad_s"]) // plot_points)
        desc = data["describing"]
        step_a = max(1, len(desc["amplitude_deg"]) // plot_points)
        near = self.nearest
        comparison: dict[str, Any] | None = None
        if near is not None:
            comparison = {
                "frequency_ratio": near.frequency_rad_s / self.measured.frequency_rad_s,
                "amplitude_ratio": near.amplitude_deg / self.measured.amplitude_deg,
            }
        a = self.angle_deg
        m = self.measured
        diagnostics = {
            # 1 for a pure sinusoid; the describing function assumes it is close to 1
            "fundamental_power_fraction": (m.amplitude_deg**2 / 2.0) / max(m.rms_deg**2, 1e-12),
            "min_deg": float(np.min(a)),
            "max_deg": float(np.max(a)),
            # time the plate spends at the true limp-home (the dead-zone holds it there)
            "time_near_true_dzpos_fraction": float(
                np.mean(np.abs(a - self.true_deg) < self.near_band_deg)
            ),
            "near_band_deg": self.near_band_deg,
        }
        return {
            "unit": self.unit_serial,
            "controller": self.case.controller,
            "compensation": self.case.compensation,
            "offset_deg": self.case.offset_deg,
            "true_dzpos_deg": self.true_deg,
            "estimate_dzpos_deg": self.estimate_deg,
            "start_deg": self.case.start_deg,
            "reference_deg": self.reference_deg,
            "region": self.region,
            "loop_stable": data["loop_stable"],
            "predicted": data["predicted"],
            "simulated": self.measured.to_dict(),
            "comparison": comparison,
            "diagnostics": diagnostics,
            "nyquist": {k: v[::step_w] for k, v in nyq.items()},
            "minus_inverse_n": {
                "amplitude_deg": desc["amplitude_deg"][::step_a],
                "value": desc["minus_inverse_n"][::step_a],
            },
        }


def build_law(unit: UnitParams, case: LimitCycleCase) -> tuple[ControlLaw, DeadZone]:
    """The named controller with the true edges, an offset position and the compensation."""
    scale = unit.resistance_at(case.temperature_c) / unit.resistance_ohm
    dz = DeadZone(unit.b_u_v * scale, unit.b_l_v * scale, unit.limp_home_deg + case.offset_deg)
    base = make_law(case.controller, unit, dz, temperature_c=case.temperature_c)
    return _case_law(base, dz, case), dz


def content_law(content: dict[str, Any], case: LimitCycleCase) -> tuple[ControlLaw, DeadZone]:
    """The law a parameter set's content describes, with the set's measured edges, its
    limp-home moved by the case's offset and the case's compensation."""
    from core.control.spec import law_from_content

    base = law_from_content(content)
    measured = content["dead_zone"]
    dz = DeadZone(
        float(measured["b_u_v"]),
        float(measured["b_l_v"]),
        float(measured["limp_home_deg"]) + case.offset_deg,
    )
    return _case_law(base, dz, case), dz


def _case_law(base: ControlLaw, dz: DeadZone, case: LimitCycleCase) -> ControlLaw:
    """``base`` with the dead-zone ``dz`` and the case's compensation."""
    config = dataclasses.replace(base.config, compensation=case.compensation)
    return ControlLaw(base.above, base.below, dz, config, inverse=base.inverse)


def run_limit_cycle_on_content(
    content: dict[str, Any], case: LimitCycleCase, driver_unit: Any, serial: str
) -> LimitCycleResult:
    """Predict and simulate one case for the law of a parameter set, from the set alone:
    the position the estimate is off from is the set's measured limp-home, the band is
    its overlap band. ``driver_unit`` (an address or a record) is the simulator the case
    runs on, the plant only."""
    law, dz = content_law(content, case)
    measured = content["dead_zone"]
    band = float(measured.get("overlap_band_deg") or 0.1)
    true_deg = float(measured["limp_home_deg"])
    return _run_case(law, dz, case, driver_unit, serial, true_deg, band)


def _run_case(
    law: ControlLaw,
    dz: DeadZone,
    case: LimitCycleCase,
    driver_unit: Any,
    serial: str,
    true_deg: float,
    band_deg: float,
) -> LimitCycleResult:
    """Predict and simulate one case for ``law`` (dead-zone estimate ``dz``) on the
    simulator ``driver_unit``; ``true_deg`` is the position the estimate is off from,
    ``band_deg`` the overlap band's half-width."""
    reference = dz.dzpos_deg if case.reference_deg is None else float(case.reference_deg)
    law.check_reference(reference)
    region, analysis = predict(law, true_deg, reference)
    t_s, angle = simulate(driver_unit, law, case, reference)
    return LimitCycleResult(
        case=case,
        unit_serial=serial,
        true_deg=true_deg,
        estimate_deg=dz.dzpos_deg,
        reference_deg=reference,
        region=region,
        analysis=analysis,
        measured=measure_oscillation(angle, t_s[1] - t_s[0]),
        t_s=t_s,
        angle_deg=angle,
        near_band_deg=max(band_deg, 0.1) + 0.1,
    )


def predict(law: ControlLaw, unit_true_deg: float, reference_deg: float) -> tuple[str, Any]:
    """(region, LimitCycleAnalysis) for the law's residue centred at the reference."""
    dz = law.dead_zone
    region = "above" if dz.dzpos_deg >= unit_true_deg else "below"
    design = law.above if region == "above" else law.below
    loop = region_loop(design, disturbance_feedback=law.config.disturbance_feedback)
    residue = CompensationResidue(
        b_l_v=dz.b_l_v,
        b_u_v=dz.b_u_v,
        true_deg=unit_true_deg,
        estimate_deg=dz.dzpos_deg,
        centre_deg=reference_deg,
        compensation="soft" if law.config.compensation == "soft" else "hard",
        soft_band_deg=law.config.soft_band_deg,
    )
    return region, find_limit_cycles(loop, residue, omega_rad_s=discrete_omega(law.config.h_s))


def simulate(
    unit: UnitParams | str, law: ControlLaw, case: LimitCycleCase, reference_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Hold at the start angle, step to the reference, return the recorded (t_s, angle_deg)."""
    driver = SimulatedThrottle(
        unit,
        seed=case.seed,
        temperature_c=case.temperature_c,
        noise=case.noise,
        start_deg=case.start_deg,
    )
    h = driver.period_s
    law.reset(case.start_deg)
    n_hold = round(case.hold_s / h)
    n_skip = round(case.transient_s / h)
    n_rec = round(case.record_s / h)
    angles = np.empty(n_rec)

    def keep(k: int, sample: Sample, _applied: float) -> None:
        if k >= n_hold + n_skip:
            angles[k - n_hold - n_skip] = sample.sensor1_deg

    closed_loop(
        driver,
        law,
        lambda k: case.start_deg if k < n_hold else reference_deg,
        n_hold + n_skip + n_rec,
        keep,
        current=True,
    )
    return np.arange(n_rec) * h, angles


def run_limit_cycle(unit: UnitParams, case: LimitCycleCase) -> LimitCycleResult:
    """Predict and simulate one case."""
    law, dz = build_law(unit, case)
    band = unit.overlap_deg / 2.0
    return _run_case(law, dz, case, unit, unit.serial, unit.limp_home_deg, band)
