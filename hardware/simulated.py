"""``SimulatedThrottle``: the core plant wrapped with sensors, noise, faults and a seeded RNG.

Lockstep: ``step()`` advances exactly one sample; there is no wall clock inside. The
order per sample is ``read()`` (the sample at the current time: one ADC conversion per
sample, so reading twice before ``step()`` gives the same values), ``write(v)`` (the
voltage for the coming sample), ``step()``. The same seed gives the same trace, bit for
bit.

Sensors: two potentiometers with opposite slopes, 12-bit ADC over the ADC range,
Gaussian noise (amplitude ≈ 3σ), and a transport delay below one sample (the angle is
taken ``sensor_delay_s`` before the end of the sample). Other throttle designs add a bow
of the primary potentiometer (a half-sine over the travel), a gain error of the
redundant one against its data-sheet slope, and current-sense noise and offset (from
their own generator, so the angle noise stream is the same with or without them).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from core.plant import UnitParams, resolve_unit
from core.plant.dynamics import (
    DEFAULT_SUBSTEPS,
    N_STATE,
    P_DITHER_AMP,
    P_DITHER_FREQ,
    P_JAMMED,
    P_KM,
    P_LOWER_ON,
    P_R,
    P_UPPER_ON,
    P_VIB_AMP,
    P_VIB_FREQ,
    X_I,
    X_OMEGA,
    X_STUCK,
    X_T,
    X_THETA,
    X_THETA_M,
    PlantModel,
    advance,
    simulate_open_loop,
)
from core.plant.params import DEG
from hardware.base import DriverDisabledError, FaultFlag, Sample, ThrottleDriver

#: samples of sensor noise drawn at a time: small, so the sample that draws the next
#: block costs tens of microseconds, not a millisecond (the stream is the same for any
#: block size: the generator draws sample after sample)
_NOISE_BLOCK = 256
# the fault bits as plain ints: an IntFlag operation costs microseconds, a sample's budget
_DRIVER_DISABLED = int(FaultFlag.DRIVER_DISABLED)
_SENSOR1_OUT_OF_RANGE = int(FaultFlag.SENSOR1_OUT_OF_RANGE)
_SENSOR2_OUT_OF_RANGE = int(FaultFlag.SENSOR2_OUT_OF_RANGE)
_OVERCURRENT = int(FaultFlag.OVERCURRENT)
_SUPPLY_LOW = int(FaultFlag.SUPPLY_LOW)
#: a potentiometer reading within this share of its travel's span beyond either stop is
#: still in range (the stops' own tolerance)
_RANGE_MARGIN = 0.01
#: below this share of the nominal supply the driver reports SUPPLY_LOW
_SUPPLY_LOW_SHARE = 0.75


@dataclass(frozen=True, slots=True)
class _SensorChain:
    """The unit's sensor chain as ``read`` applies it every sample, taken from the unit
    once: the potentiometers' scaling and bow, the ADC, the in-range windows and the
    driver's fault thresholds."""

    offset1_v: float
    slope1_v_per_deg: float
    offset2_v: float
    slope2_v_per_deg: float
    bow_deg: float
    gain2_error: float
    lower_deg: float
    span_deg: float
    adc_min_v: float
    adc_lsb_v: float
    adc_top: int
    lo1_v: float
    hi1_v: float
    lo2_v: float
    hi2_v: float
    current_limit_a: float
    supply_low_v: float

    @classmethod
    def of(cls, u: UnitParams) -> _SensorChain:
        windows = []
        for offset, slope in (
            (u.sensor1_offset_v, u.sensor1_slope_v_per_deg),
            (u.sensor2_offset_v, u.sensor2_slope_v_per_deg),
        ):
            a, b = offset + slope * u.lower_stop_deg, offset + slope * u.upper_stop_deg
            lo, hi = min(a, b), max(a, b)
            margin = _RANGE_MARGIN * (hi - lo)
            windows += [lo - margin, hi + margin]
        lo1, hi1, lo2, hi2 = windows
        return cls(
            u.sensor1_offset_v,
            u.sensor1_slope_v_per_deg,
            u.sensor2_offset_v,
            u.sensor2_slope_v_per_deg,
            u.sensor_bow_deg,
            u.sensor2_gain_error,
            u.lower_stop_deg,
            u.upper_stop_deg - u.lower_stop_deg,
            u.adc_min_v,
            u.adc_lsb_v,
            (1 << u.adc_bits) - 1,
            lo1,
            hi1,
            lo2,
            hi2,
            u.current_limit_a - 1e-9,
            _SUPPLY_LOW_SHARE * u.supply_v,
        )

    def convert(self, v: float) -> float:
        """The ADC: ``v`` quantised to its LSB and clipped to its range [V]."""
        counts = round((v - self.adc_min_v) / self.adc_lsb_v)
        counts = 0 if counts < 0 else self.adc_top if counts > self.adc_top else counts
        return self.adc_min_v + counts * self.adc_lsb_v


class SensorFault(enum.Enum):
    """What can go wrong with one potentiometer."""

    DRIFT = "drift"  # offset grows at a rate [V/s]
    OPEN = "open"  # wiper open: the pull-down reads the ADC's lower rail
    SHORT = "short"  # wiper shorted to the reference: reads the upper rail


@dataclass(frozen=True, slots=True)
class _SensorFaultState:
    kind: SensorFault
    start_s: float
    rate_v_per_s: float = 0.0


class SimulatedThrottle(ThrottleDriver):
    """A simulated throttle unit behind the driver interface.

    Parameters
    ----------
    unit : a :class:`UnitParams` or a unit address (``nominal``, ``spread:SEED:INDEX``)
    seed : seed of the sensor-noise generator
    temperature_c : unit temperature (scales the armature resistance), -40…120 °C
    noise : add sensor noise (quantisation is always applied)
    start_deg : initial plate angle; default limp-home, at rest
    substeps : integration sub-steps per sample
    """

    period_s = 1e-3

    def __init__(
        self,
        unit: UnitParams | str = "nominal",
        *,
        seed: int = 0,
        temperature_c: float = 20.0,
        noise: bool = True,
        start_deg: float | None = None,
        substeps: int = DEFAULT_SUBSTEPS,
    ) -> None:
        self.unit = resolve_unit(unit) if isinstance(unit, str) else unit
        self.seed = int(seed)
        self.noise = bool(noise)
        self.substeps = int(substeps)
        if self.substeps < 2:
            raise ValueError(f"substeps must be >= 2, got {substeps}")
        self._temperature_c = float(temperature_c)
        self._model = PlantModel.from_unit(self.unit, self._temperature_c)
        self._delay_sub = min(
            self.substeps - 1, round(self.unit.sensor_delay_s / self.period_s * self.substeps)
        )
        self._rng = np.random.default_rng(self.seed)
        self._noise_sigma_deg = self.unit.noise_amplitude_deg / 3.0
        self._noise: list[tuple[float, float]] = []
        self._noise_pos = 0
        self._tick_noise: tuple[float, float] | None = None
        self._x = np.zeros(N_STATE)
        start = self.unit.limp_home_deg if start_deg is None else float(start_deg)
        if not self.unit.lower_stop_deg <= start <= self.unit.upper_stop_deg:
            raise ValueError(f"start_deg={start} is outside the travel")
        self._x[X_THETA] = start * DEG
        self._x[X_STUCK] = 1.0
        self._measured_deg = start
        self._enabled = True
        self._command_v = 0.0
        self._applied_v = 0.0
        self.supply_v = self.unit.supply_v
        self._sensor_faults: dict[int, _SensorFaultState] = {}
        self._chain = _SensorChain.of(self.unit)
        u = self.unit
        self._current_sense = u.current_noise_a != 0.0 or u.current_offset_a != 0.0
        self._current_rng = np.random.default_rng([self.seed & 0xFFFFFFFF, 1])
        self._tick_current_noise: float | None = None
        self._current_noise: list[float] = []
        self._current_noise_pos = 0
        self._x[X_THETA_M] = self._x[X_THETA]

    # --- driver interface -----------------------------------------------------------
    @property
    def t_s(self) -> float:
        return float(self._x[X_T])

    @property
    def enabled(self) -> bool:
        return self._enabled

    def enable(self) -> None:
        self._enabled = True

    def disable(self) -> None:
        self._enabled = False
        self._command_v = 0.0

    def write(self, voltage_v: float) -> float:
        if not self._enabled:
            raise DriverDisabledError("motor is disabled (safe state); enable() first")
        v = float(voltage_v)
        if v != v:  # NaN
            raise ValueError("voltage_v is NaN")
        res = self.unit.command_resolution_v
        if abs(v) < 1e6:  # the driver's resolution (an infinite command is just limited)
            v = round(v / res) * res
        self._command_v = v
        return self._limited(v)

    def read(self) -> Sample:
        c = self._chain
        theta = self._measured_deg
        if not self.noise:
            n1 = n2 = 0.0
        else:
            # one ADC conversion per sample: reading twice in a sample gives the same values
            if self._tick_noise is None:
                self._tick_noise = self._next_noise()
            n1, n2 = self._tick_noise
        theta1 = theta2 = theta
        if c.bow_deg != 0.0:
            theta1 = theta + c.bow_deg * math.sin(math.pi * (theta - c.lower_deg) / c.span_deg)
        if c.gain2_error != 0.0:
            theta2 = theta * (1.0 + c.gain2_error)
        v1 = c.offset1_v + c.slope1_v_per_deg * (theta1 + n1)
        v2 = c.offset2_v + c.slope2_v_per_deg * (theta2 + n2)
        if self._sensor_faults:
            v1 = self._sensor_fault(1, v1)
            v2 = self._sensor_fault(2, v2)
        v1, v2 = c.convert(v1), c.convert(v2)
        bits = 0
        if not self._enabled:
            bits |= _DRIVER_DISABLED
        if not c.lo1_v <= v1 <= c.hi1_v:
            bits |= _SENSOR1_OUT_OF_RANGE
        if not c.lo2_v <= v2 <= c.hi2_v:
            bits |= _SENSOR2_OUT_OF_RANGE
        current = float(self._x[X_I])
        if abs(current) >= c.current_limit_a:
            bits |= _OVERCURRENT
        if self._current_sense:
            current += self._sensed_current_error()
        if self.supply_v < c.supply_low_v:
            bits |= _SUPPLY_LOW
        return Sample(
            self.t_s,
            v1,
            v2,
            (v1 - c.offset1_v) / c.slope1_v_per_deg,
            (v2 - c.offset2_v) / c.slope2_v_per_deg,
            current,
            self.supply_v,
            self._applied_v,
            FaultFlag(bits) if bits else FaultFlag.NONE,
        )

    def _sensed_current_error(self) -> float:
        """The current sense's offset and this sample's noise [A]."""
        u = self.unit
        if self._tick_current_noise is None:
            self._tick_current_noise = (
                self._next_current_noise() if u.current_noise_a > 0.0 and self.noise else 0.0
            )
        return u.current_offset_a + self._tick_current_noise

    def step(self) -> None:
        self._tick_noise = None
        self._tick_current_noise = None
        v = self._limited(self._command_v) if self._enabled else 0.0
        m = self._model
        self._measured_deg = advance(
            self._x,
            v,
            self.period_s,
            self.substeps,
            self._delay_sub,
            m.params,
            m.up_off,
            m.up_tq,
            m.lo_off,
            m.lo_tq,
        )
        self._applied_v = v

    def run_open_loop(self, voltages_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply a whole voltage sequence in one compiled loop (no noise, no faults).

        Returns the true (delayed) angle [deg] and the current [A] per sample; the
        driver's state advances as if ``write``/``step`` had been called per sample.
        """
        u = np.asarray(voltages_v, dtype=np.float64)
        lim = self._voltage_limit_v
        u = np.clip(u, -lim, lim) if self._enabled else np.zeros_like(u)
        theta = np.empty_like(u)
        current = np.empty_like(u)
        m = self._model
        simulate_open_loop(
            self._x,
            u,
            self.period_s,
            self.substeps,
            self._delay_sub,
            m.params,
            m.up_off,
            m.up_tq,
            m.lo_off,
            m.lo_tq,
            theta,
            current,
        )
        self._tick_noise = None
        self._tick_current_noise = None
        if u.size:
            self._measured_deg = float(theta[-1])
            self._applied_v = float(u[-1])
        return theta, current

    # --- truth, environment and faults ----------------------------------------------
    @property
    def true_angle_deg(self) -> float:
        return float(self._x[X_THETA] / DEG)

    @property
    def true_velocity_deg_s(self) -> float:
        return float(self._x[X_OMEGA] / DEG)

    @property
    def true_motor_angle_deg(self) -> float:
        """The motor side of the gear, in plate degrees (the plate's with no backlash)."""
        return (
            float(self._x[X_THETA_M] / DEG) if self.unit.backlash_deg > 0 else self.true_angle_deg
        )

    @property
    def stuck(self) -> bool:
        return bool(self._x[X_STUCK])

    @property
    def model(self) -> PlantModel:
        return self._model

    @property
    def temperature_c(self) -> float:
        return self._temperature_c

    @temperature_c.setter
    def temperature_c(self, value: float) -> None:
        keep = self._model.params.copy()
        self._model = PlantModel.from_unit(self.unit, float(value))
        for idx in (P_VIB_AMP, P_VIB_FREQ, P_DITHER_AMP, P_DITHER_FREQ, P_JAMMED):
            self._model.params[idx] = keep[idx]
        self._model.params[P_UPPER_ON] = keep[P_UPPER_ON]
        self._model.params[P_LOWER_ON] = keep[P_LOWER_ON]
        self._temperature_c = float(value)

    def set_dither(self, amplitude_v: float, frequency_hz: float = 200.0) -> None:
        """Add a sinusoidal dither to the motor voltage (0 switches it off)."""
        if amplitude_v < 0 or frequency_hz <= 0:
            raise ValueError("dither amplitude must be >= 0 and frequency > 0")
        self._model.params[P_DITHER_AMP] = amplitude_v
        self._model.params[P_DITHER_FREQ] = frequency_hz

    def set_engine_vibration(self, amplitude_v: float, frequency_hz: float = 150.0) -> None:
        """Engine vibration: a torque on the plate, given as its motor-voltage equivalent."""
        if amplitude_v < 0 or frequency_hz <= 0:
            raise ValueError("vibration amplitude must be >= 0 and frequency > 0")
        p = self._model.params
        p[P_VIB_AMP] = amplitude_v * p[P_KM] / p[P_R]
        p[P_VIB_FREQ] = frequency_hz

    def inject_sensor_fault(
        self, sensor: int, kind: SensorFault | str, rate_v_per_s: float = 0.5
    ) -> None:
        """Inject a fault on potentiometer 1 or 2 (drift, open or short)."""
        if sensor not in (1, 2):
            raise ValueError(f"sensor must be 1 or 2, got {sensor}")
        self._sensor_faults[sensor] = _SensorFaultState(SensorFault(kind), self.t_s, rate_v_per_s)

    def jam(self, jammed: bool = True) -> None:
        """Plate jam: the plate is held where it is, whatever the torque."""
        self._model.params[P_JAMMED] = 1.0 if jammed else 0.0
        if jammed:
            self._x[X_OMEGA] = 0.0

    def break_spring(self, which: str) -> None:
        """Spring breakage: ``upper`` (closing) or ``lower`` (opening) spring."""
        idx = {"upper": P_UPPER_ON, "lower": P_LOWER_ON}.get(which)
        if idx is None:
            raise ValueError(f"which must be 'upper' or 'lower', got {which!r}")
        self._model.params[idx] = 0.0

    def drop_supply(self, supply_v: float) -> None:
        """Supply drop: the motor voltage is limited by the (lower) supply."""
        if supply_v < 0:
            raise ValueError(f"supply_v must be >= 0, got {supply_v}")
        self.supply_v = float(supply_v)

    def clear_faults(self) -> None:
        """Remove every injected fault (sensors, jam, springs, supply)."""
        self._sensor_faults.clear()
        p = self._model.params
        p[P_JAMMED] = 0.0
        p[P_UPPER_ON] = 1.0
        p[P_LOWER_ON] = 1.0
        self.supply_v = self.unit.supply_v

    # --- internals ------------------------------------------------------------------
    @property
    def supply_v(self) -> float:
        """The supply voltage [V]: with the unit's own limit, it limits the motor voltage."""
        return self._supply_v

    @supply_v.setter
    def supply_v(self, value: float) -> None:
        self._supply_v = float(value)
        self._voltage_limit_v = min(self.unit.voltage_limit_v, self._supply_v)

    def _limited(self, v: float) -> float:
        lim = self._voltage_limit_v
        return -lim if v < -lim else lim if v > lim else v

    def _next_noise(self) -> tuple[float, float]:
        if self._noise_pos >= len(self._noise):
            block = self._rng.normal(0.0, self._noise_sigma_deg, size=(_NOISE_BLOCK, 2))
            self._noise = [(a, b) for a, b in block.tolist()]  # Python floats: cheap to index
            self._noise_pos = 0
        row = self._noise[self._noise_pos]
        self._noise_pos += 1
        return row

    def _next_current_noise(self) -> float:
        if self._current_noise_pos >= len(self._current_noise):
            sigma = self.unit.current_noise_a
            block = self._current_rng.normal(0.0, sigma, size=_NOISE_BLOCK)
            self._current_noise = block.tolist()
            self._current_noise_pos = 0
        value = self._current_noise[self._current_noise_pos]
        self._current_noise_pos += 1
        return value

    def _sensor_fault(self, sensor: int, v: float) -> float:
        f = self._sensor_faults.get(sensor)
        if f is None:
            return v
        if f.kind is SensorFault.DRIFT:
            return v + f.rate_v_per_s * (self.t_s - f.start_s)
        if f.kind is SensorFault.OPEN:
            return self.unit.adc_min_v
        return self.unit.adc_max_v
