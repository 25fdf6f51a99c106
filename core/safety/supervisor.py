"""The level-2 supervisor (EGAS idea): a small state machine, independent of the control law.

It watches what the loop reads and what it is about to command, once per sample:

* redundant-sensor plausibility: both sensors in degrees (opposite slopes already
  converted); a disagreement above ``disagreement_fraction`` of the range or a sensor
  out of range is *assumed* at once and *confirmed* after ``debounce_s``;
* jam: in closed loop, ``|r - theta| > jam_error_deg`` for longer than ``jam_time_s``;
* bus: a fault the bus driver detected (CRC, alive counter, timeout) is confirmed at once;
* limits: an active reference outside its range or a command beyond the voltage limit
  is confirmed at once;
* loop health: more than ``max_consecutive_overruns`` missed deadlines in a row
  (reported by the pacing through :meth:`Supervisor.report_overruns`).

Confirmed faults latch until :meth:`Supervisor.reset`. The per-sample path uses
scalars only (no arrays, no containers), so it is cheap and allocation-free apart from
Python's own float boxing.
"""

from __future__ import annotations

import math

from core.safety.config import SafetyFault, SupervisorConfig

_PLAUS = int(SafetyFault.PLAUSIBILITY)
_RANGE = int(SafetyFault.SENSOR_RANGE)
_JAM = int(SafetyFault.JAM)
_OVERRUN = int(SafetyFault.OVERRUN)
_BUS = int(SafetyFault.BUS)
_REF = int(SafetyFault.REFERENCE_LIMIT)
_VOLT = int(SafetyFault.VOLTAGE_LIMIT)


class Supervisor:
    """Per-sample fault detection with debounce and latching.

    Parameters
    ----------
    config : the limits and times

    Attributes
    ----------
    confirmed : latched :class:`SafetyFault` bits (int) until :meth:`reset`
    assumed : bits assumed in the last sample but not (yet) confirmed
    first_confirmed_tick : sample index of the first confirmation since the last reset
        (-1 if none); the index counts :meth:`check` calls since construction
    """

    __slots__ = (
        "_debounce",
        "_dis",
        "_hi",
        "_jam_count",
        "_jam_err",
        "_jam_ticks",
        "_lo",
        "_max_run",
        "_plaus_count",
        "_rhi",
        "_rlo",
        "_vlim",
        "assumed",
        "config",
        "confirmed",
        "first_confirmed_tick",
        "last_error_deg",
        "last_overrun_run",
        "last_reference_deg",
        "last_sensor1_deg",
        "last_sensor2_deg",
        "last_voltage_v",
        "tick",
    )

    def __init__(self, config: SupervisorConfig | None = None) -> None:
        cfg = config or SupervisorConfig()
        self.config = cfg
        margin = cfg.range_margin_fraction * cfg.range_deg
        self._lo = cfg.range_min_deg - margin
        self._hi = cfg.range_max_deg + margin
        self._dis = cfg.disagreement_limit_deg
        self._debounce = cfg.debounce_ticks
        self._jam_err = cfg.jam_error_deg
        self._jam_ticks = cfg.jam_ticks
        self._max_run = cfg.max_consecutive_overruns
        self._vlim = cfg.voltage_limit_v
        self._rlo = cfg.reference_min_deg
        self._rhi = cfg.reference_max_deg
        self.tick = 0
        self.confirmed = 0
        self.first_confirmed_tick = -1
        self.last_overrun_run = 0
        self.reset()

    def reset(self) -> None:
        """Clear the latched faults and the debounce counters (operator reset)."""
        self.confirmed = 0
        self.assumed = 0
        self.first_confirmed_tick = -1
        self._plaus_count = 0
        self._jam_count = 0
        nan = math.nan
        self.last_sensor1_deg = nan
        self.last_sensor2_deg = nan
        self.last_error_deg = nan
        self.last_reference_deg = nan
        self.last_voltage_v = nan

    def check(
        self,
        sensor1_deg: float,
        sensor2_deg: float,
        reference_deg: float,
        voltage_v: float,
        closed_loop: bool,
        bus_fault: bool,
    ) -> int:
        """Check one sample; returns the bits *newly* confirmed in it (0 almost always).

        Parameters
        ----------
        sensor1_deg, sensor2_deg : the primary and redundant sensor in degrees [deg]
            (NaN: no reading, counts as out of range)
        reference_deg : the active reference [deg]; ignored unless ``closed_loop``
        voltage_v : the voltage the loop is about to command [V] (0 when off)
        closed_loop : True while a reference drives the control law
        bus_fault : True when the bus driver reports a bus fault in this sample
        """
        new = 0
        assumed = 0
        lo = self._lo
        hi = self._hi
        # plausibility (range and disagreement), debounced
        bad_range = not (lo <= sensor1_deg <= hi and lo <= sensor2_deg <= hi)
        bad_agree = not abs(sensor1_deg - sensor2_deg) <= self._dis
        if bad_range or bad_agree:
            self._plaus_count += 1
            kind = (_RANGE if bad_range else 0) | (_PLAUS if bad_agree else 0)
            if self._plaus_count > self._debounce:
                new |= kind
            else:
                assumed |= kind
        else:
            self._plaus_count = 0
        # jam: closed loop only, on the primary sensor
        if closed_loop:
            err = reference_deg - sensor1_deg
            if not abs(err) <= self._jam_err:
                self._jam_count += 1
                if self._jam_count > self._jam_ticks:
                    new |= _JAM
            else:
                self._jam_count = 0
            if not self._rlo <= reference_deg <= self._rhi:
                new |= _REF
        else:
            self._jam_count = 0
        if not abs(voltage_v) <= self._vlim:
            new |= _VOLT
        if bus_fault:
            new |= _BUS
        self.assumed = assumed
        new &= ~self.confirmed
        if new:
            self._confirm(new, sensor1_deg, sensor2_deg, reference_deg, voltage_v)
        self.tick += 1
        return new

    def report_overruns(self, consecutive: int) -> int:
        """The pacing's current run of missed deadlines; returns newly confirmed bits."""
        if consecutive > self._max_run and not self.confirmed & _OVERRUN:
            self.last_overrun_run = consecutive
            self._confirm(_OVERRUN, math.nan, math.nan, math.nan, math.nan)
            return _OVERRUN
        return 0

    def _confirm(self, bits: int, s1: float, s2: float, ref: float, volts: float) -> None:
        if not self.confirmed:
            self.first_confirmed_tick = self.tick
        self.confirmed |= bits
        if s1 == s1 or s2 == s2 or ref == ref or volts == volts:
            self.last_sensor1_deg = s1
            self.last_sensor2_deg = s2
            self.last_reference_deg = ref
            self.last_voltage_v = volts
            self.last_error_deg = ref - s1

    def describe(self, bits: int) -> str:
        """A one-line reason for ``bits`` with the values that confirmed them."""
        cfg = self.config
        parts = []
        s1, s2 = self.last_sensor1_deg, self.last_sensor2_deg
        if bits & _RANGE:
            parts.append(
                f"sensor out of range: s1={s1:.2f} deg, s2={s2:.2f} deg outside "
                f"[{self._lo:.2f}, {self._hi:.2f}] deg for > {cfg.debounce_s * 1e3:g} ms"
            )
        if bits & _PLAUS:
            parts.append(
                f"sensors disagree: |s1 - s2| = {abs(s1 - s2):.2f} deg > "
                f"{self._dis:.2f} deg for > {cfg.debounce_s * 1e3:g} ms"
            )
        if bits & _JAM:
            parts.append(
                f"jam: |r - theta| = {abs(self.last_error_deg):.2f} deg > "
                f"{cfg.jam_error_deg:g} deg for > {cfg.jam_time_s:g} s"
            )
        if bits & _OVERRUN:
            parts.append(
                f"{self.last_overrun_run} consecutive missed deadlines "
                f"(> {cfg.max_consecutive_overruns})"
            )
        if bits & _BUS:
            parts.append("bus fault reported by the driver")
        if bits & _REF:
            parts.append(
                f"reference_deg={self.last_reference_deg!r} outside "
                f"[{cfg.reference_min_deg}, {cfg.reference_max_deg}] deg"
            )
        if bits & _VOLT:
            parts.append(f"voltage_v={self.last_voltage_v!r} beyond ±{cfg.voltage_limit_v} V")
        return "; ".join(parts) if parts else "no fault"
