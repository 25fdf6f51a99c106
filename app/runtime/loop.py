"""The loop body: one tick of a unit (read, decide, write, publish, step) and its commands.

:class:`UnitLoop` holds the mode, setpoints, the law, the running experiment and the
latched faults; the pacing (:mod:`app.runtime.pacing`) calls :meth:`UnitLoop.tick`
once per sample and :meth:`UnitLoop.handle` for each command. Every exception in a
tick and every persistent driver fault puts the motor off and latches a fault until
``reset_fault``.
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.runtime import layout as L
from app.runtime.protocol import (
    INJECTABLE,
    ControlLaw,
    ExperimentRecord,
    LawSpec,
    Mode,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
    runtime_fault_bits,
)
from core.safety import Supervisor
from hardware.base import DriverDisabledError, FaultFlag, Sample, ThrottleDriver

Emit = Callable[[tuple[Any, ...]], None]
_NAN = math.nan
_DISABLED = int(FaultFlag.DRIVER_DISABLED)
_BUS = int(FaultFlag.BUS_CRC | FaultFlag.BUS_COUNTER | FaultFlag.BUS_TIMEOUT)
_NOT_GENERIC = _DISABLED | _BUS  # bus faults go through the supervisor, at once
_WATCHDOG = int(RuntimeFault.WATCHDOG)  # an IntFlag operation costs microseconds per tick
_MODES = {"off": Mode.OFF, "voltage": Mode.VOLTAGE, "closed_loop": Mode.CLOSED_LOOP}


def import_object(path: str) -> Any:
    """``"package.module:attr"`` (or ``package.module.attr``) → the object."""
    module, sep, attr = path.partition(":")
    if not sep:
        module, _, attr = path.rpartition(".")
    if not module or not attr:
        raise ValueError(f"factory must look like 'package.module:function', got {path!r}")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def build_law(spec: LawSpec) -> ControlLaw:
    """Build the control law from its factory spec (inside the worker)."""
    law = import_object(spec.factory)(**spec.kwargs)
    if not callable(getattr(law, "update", None)) or not callable(getattr(law, "reset", None)):
        raise ValueError(f"factory {spec.factory!r} did not return a law with reset/update")
    return law  # type: ignore[no-any-return]


class GuardedDriver(ThrottleDriver):
    """A driver wrapper that honours the watchdog's force-disable word in shared memory.

    Before every ``write`` and ``step`` it checks ``header[FORCE_DISABLE]``; when set it
    disables the inner driver first, so whatever the worker was doing when it stalled,
    its first action on waking is the safe state.
    """

    def __init__(self, inner: ThrottleDriver, header_mv: memoryview) -> None:
        self.inner = inner
        self._hdr = header_mv
        self.period_s = inner.period_s

    @property
    def forced(self) -> bool:
        return bool(self._hdr[L.H_FORCE_DISABLE])

    @property
    def enabled(self) -> bool:
        return self.inner.enabled

    def read(self) -> Sample:
        return self.inner.read()

    def write(self, voltage_v: float) -> float:
        if self._hdr[L.H_FORCE_DISABLE]:
            self.inner.disable()
            raise DriverDisabledError("motor forced off by the watchdog")
        return self.inner.write(voltage_v)

    def disable(self) -> None:
        self.inner.disable()

    def enable(self) -> None:
        if self._hdr[L.H_FORCE_DISABLE]:
            raise DriverDisabledError("motor forced off by the watchdog; reset the fault first")
        self.inner.enable()

    def step(self) -> None:
        if self._hdr[L.H_FORCE_DISABLE] and self.inner.enabled:
            self.inner.disable()
        self.inner.step()

    def close(self) -> None:
        self.inner.close()


class UnitLoop:
    """One unit's loop state and tick.

    Parameters
    ----------
    driver : the (guarded) driver
    law : the control law, or None
    config : the runtime configuration
    segment : the shared-memory segment (ring + header)
    emit : puts an event tuple on the way back to the app (never blocks)
    """

    def __init__(
        self,
        driver: GuardedDriver,
        law: ControlLaw | None,
        config: RuntimeConfig,
        segment: L.TelemetrySegment,
        emit: Emit,
    ) -> None:
        self.driver = driver
        self.law = law
        self.config = config
        self._emit = emit
        self._hdr = segment.header_mv
        self._ring = segment.ring_buf
        self._cap = segment.capacity
        self._size = L.RECORD_DTYPE.itemsize
        self._pack = L.RECORD_STRUCT.pack_into
        self._words = self._size // 8
        self._ring_q = segment.ring_q
        self._exp_q = memoryview(bytearray(8)).cast("q")
        self.seq = int(self._hdr[L.H_HEAD])  # continue across worker restarts
        self.tick_index = 0
        self.mode = Mode.OFF
        self.voltage_v = 0.0
        self.reference_deg = _NAN
        self.faults = 0
        self.fault_message: str | None = None
        #: wall-clock time [s since the epoch] the first latched fault latched (for the banner)
        self.fault_wall_time_s: float | None = None
        #: counts the laws installed by set_law (the state report tells laws apart by it)
        self.law_version = 0
        self.decimation = config.decimation
        self._dec_count = 0
        self._fault_ticks = 0
        self._law_reset_pending = False
        #: the level-2 supervisor (independent of the law), checked every tick
        self.safety = Supervisor(config.supervisor_config())
        # experiment state
        self._exp_rid: int | None = None
        self._exp_fn: Callable[[], float] | None = None
        self._exp_call: Callable[[int], float] | None = None
        self._exp_target_voltage = True
        self._exp_k = 0
        self._exp_n = 0
        self._exp_buf = bytearray()
        self._exp_prev = Mode.OFF
        driver.disable()
        self._hdr[L.H_MODE] = int(Mode.OFF)
        self._hdr[L.H_FAULTS] = 0
        self._hdr[L.H_DECIMATION] = self.decimation
        self._hdr[L.H_SAFETY_ASSUMED] = 0
        self._hdr[L.H_SAFETY_FIRST_TICK] = -1

    @property
    def header(self) -> memoryview:
        """The segment's int64 header words (the pacer stamps its timing there too)."""
        return self._hdr

    # --- the hot path ---------------------------------------------------------------
    def tick(self) -> None:
        """One sample: read, compute, write, publish, step (never raises)."""
        drv = self.driver
        ref = _NAN
        cmd_v = 0.0
        applied = 0.0
        comp = bu = bl = dz = _NAN
        region = -1
        t_s = s1 = s2 = cur = _NAN
        dfaults = 0
        try:
            if self._hdr[L.H_FORCE_DISABLE] and not self.faults & _WATCHDOG:
                self._latch(RuntimeFault.WATCHDOG, "watchdog: heartbeat stalled, motor forced off")
            s = drv.read()
            t_s, s1, s2, cur = s.t_s, s.sensor1_deg, s.sensor2_deg, s.current_a
            dfaults = int(s.faults)
            if dfaults & ~_NOT_GENERIC:
                self._fault_ticks += 1
                if self._fault_ticks >= self.config.fault_debounce_ticks and not (
                    self.faults & RuntimeFault.DRIVER_FAULT
                ):
                    self._latch(
                        RuntimeFault.DRIVER_FAULT,
                        f"driver fault {FaultFlag(dfaults & ~_DISABLED)!r}",
                    )
            else:
                self._fault_ticks = 0
            mode = self.mode
            ref_active = False
            if mode is not Mode.OFF:
                law = self.law
                takes_current = getattr(law, "measures_current", False)
                if self._law_reset_pending and law is not None:
                    self._law_reset_pending = False
                    law.reset(s1)
                    if self.reference_deg != self.reference_deg:
                        self.reference_deg = s1
                if mode is Mode.VOLTAGE:
                    cmd_v = self.voltage_v
                elif mode is Mode.CLOSED_LOOP:
                    ref = self.reference_deg
                    ref_active = True
                    cmd_v = (
                        law.update(s1, ref, cur) if takes_current else law.update(s1, ref)  # type: ignore[union-attr]
                    )
                else:
                    fn = self._exp_fn
                    x = fn() if fn is not None else self._exp_call(self._exp_k)  # type: ignore[misc]
                    if self._exp_target_voltage:
                        cmd_v = x
                    else:
                        ref = x
                        ref_active = True
                        cmd_v = law.update(s1, ref, cur) if takes_current else law.update(s1, ref)  # type: ignore[union-attr]
                if cmd_v != cmd_v:
                    raise ValueError("commanded voltage is NaN")
            # the level-2 supervisor sees the sample and the command before the motor does
            sup = self.safety
            new = sup.check(s1, s2, ref, cmd_v, ref_active, bool(dfaults & _BUS))
            self._hdr[L.H_SAFETY_ASSUMED] = sup.assumed
            if new:
                self._latch_safety(new, dfaults)  # motor off; the record keeps the command
            elif mode is not Mode.OFF:
                applied = drv.write(cmd_v)
                if law is not None and (mode is Mode.CLOSED_LOOP or not self._exp_target_voltage):
                    tel = getattr(law, "telemetry", None)
                    if tel:
                        n = len(tel)
                        comp = tel[0]
                        if n > 1:
                            region = int(tel[1])
                        if n > 4:
                            bu, bl, dz = tel[2], tel[3], tel[4]
        except Exception as exc:
            self._latch(RuntimeFault.EXCEPTION, f"{type(exc).__name__}: {exc}")
            cmd_v = applied = 0.0
        self._hdr[L.H_DRIVER_FAULTS] = dfaults
        record = (
            -1,  # the slot's seq is stored last (per-slot seqlock, see reader)
            self.tick_index,
            t_s,
            ref,
            s1,
            s2,
            cmd_v,
            applied,
            comp,
            cur,
            bu,
            bl,
            dz,
            region,
            dfaults,
            self.faults,
            int(self.mode),
        )
        published = -1
        self._dec_count += 1
        if self._dec_count >= self.decimation:
            self._dec_count = 0
            published = self.seq
            slot = published % self._cap
            self._ring_q[slot * self._words] = -1  # invalid while being written
            self._pack(self._ring, slot * self._size, *record)
            self._ring_q[slot * self._words] = published
            self.seq = published + 1
            self._hdr[L.H_HEAD] = self.seq
        if self.mode is Mode.EXPERIMENT:
            k = self._exp_k
            self._pack(self._exp_buf, k * self._size, *record)
            self._exp_q[k * self._words] = published
            self._exp_k = k + 1
            if self._exp_k >= self._exp_n:
                self._finish_experiment(None)
        try:
            drv.step()
        except Exception as exc:
            self._latch(RuntimeFault.EXCEPTION, f"step: {type(exc).__name__}: {exc}")
        self.tick_index += 1

    # --- faults ---------------------------------------------------------------------
    def _latch_safety(self, safety_bits: int, driver_faults: int = 0) -> None:
        """Latch what the supervisor confirmed (motor off) with its reason."""
        if self._hdr[L.H_SAFETY_FIRST_TICK] < 0:
            self._hdr[L.H_SAFETY_FIRST_TICK] = self.tick_index
        message = f"supervisor: {self.safety.describe(safety_bits)}"
        if driver_faults & _BUS:
            message += f" ({FaultFlag(driver_faults & _BUS)!r})"
        self._latch(RuntimeFault(runtime_fault_bits(safety_bits)), message)

    def report_overruns(self, consecutive: int) -> None:
        """The pacing's run of missed deadlines, judged by the supervisor."""
        new = self.safety.report_overruns(consecutive)
        if new:
            self._latch_safety(new)

    def fail(self, message: str) -> None:
        """Latch an exception raised outside the tick body (motor off)."""
        self._latch(RuntimeFault.EXCEPTION, message)

    def _latch(self, bit: RuntimeFault, message: str) -> None:
        self.driver.disable()
        new = bool(bit & ~self.faults)
        self.faults |= int(bit)
        self._hdr[L.H_FAULTS] = self.faults
        if self.fault_message is None:
            self.fault_message = message
            self.fault_wall_time_s = time.time()
        if self.mode == Mode.EXPERIMENT:
            self._finish_experiment(f"fault: {message}")
        self._set_mode(Mode.OFF)
        if new:
            self._emit(("fault", self.faults, message))

    def _set_mode(self, mode: Mode) -> None:
        self.mode = mode
        self._hdr[L.H_MODE] = int(mode)

    # --- experiments ----------------------------------------------------------------
    def _finish_experiment(self, error: str | None) -> None:
        n_done = self._exp_k
        records = np.frombuffer(self._exp_buf, dtype=L.RECORD_DTYPE, count=n_done)
        rec = ExperimentRecord(
            target="voltage" if self._exp_target_voltage else "reference",
            n_samples=self._exp_n,
            records=records,
            completed=error is None and n_done == self._exp_n,
            error=error,
        )
        self._emit(("experiment", self._exp_rid, rec))
        prev = self._exp_prev
        self._exp_rid = self._exp_fn = self._exp_call = None
        self._exp_buf = bytearray()
        self._exp_q = memoryview(bytearray(8)).cast("q")
        if error is not None:
            return
        if prev == Mode.OFF:
            self.driver.disable()
        elif prev == Mode.CLOSED_LOOP and self._exp_target_voltage:
            self._law_reset_pending = True  # bumpless return from open loop
        self._set_mode(prev)

    def _start_experiment(self, rid: int, signal: Any, target: str) -> dict[str, Any]:
        if self.mode == Mode.EXPERIMENT:
            raise RuntimeCommandError("an experiment is already running; cancel it first")
        if target not in ("voltage", "reference"):
            raise RuntimeCommandError(f"target must be 'voltage' or 'reference', got {target!r}")
        if target == "reference" and self.law is None:
            raise RuntimeCommandError("target='reference' needs a control law; none is set")
        n = int(getattr(signal, "n_samples", 0))
        if n < 1:
            raise RuntimeCommandError(f"signal.n_samples must be >= 1, got {n}")
        fn = getattr(signal, "next", None)
        if not callable(fn) and not callable(signal):
            raise RuntimeCommandError("signal must have next() or be callable(k)")
        self._enable()
        self._exp_fn = fn if callable(fn) else None
        self._exp_call = None if callable(fn) else signal
        self._exp_target_voltage = target == "voltage"
        self._exp_k = 0
        self._exp_n = n
        self._exp_buf = bytearray(n * self._size)
        self._exp_q = memoryview(self._exp_buf).cast("q")
        self._exp_rid = rid
        self._exp_prev = self.mode
        if target == "reference" and self.mode != Mode.CLOSED_LOOP:
            self._law_reset_pending = True
        self._set_mode(Mode.EXPERIMENT)
        return {"n_samples": n, "target": target}

    # --- commands -------------------------------------------------------------------
    def _enable(self) -> None:
        if self.faults:
            raise RuntimeCommandError(
                f"fault latched ({self.fault_message}); send reset_fault first"
            )
        try:
            self.driver.enable()
        except DriverDisabledError as exc:
            raise RuntimeCommandError(str(exc)) from None

    def _check_voltage(self, value: Any) -> float:
        v = float(value)
        lim = self.config.voltage_limit_v
        if not math.isfinite(v) or abs(v) > lim:
            raise RuntimeCommandError(f"voltage_v={value!r} is outside ±{lim} V")
        return v

    def _check_reference(self, value: Any) -> float:
        r = float(value)
        lo, hi = self.config.reference_min_deg, self.config.reference_max_deg
        if not math.isfinite(r) or not lo <= r <= hi:
            raise RuntimeCommandError(f"reference_deg={value!r} is outside [{lo}, {hi}] deg")
        # the law's own limits (travel, the guard band around the dead-zone in "refuse"
        # mode) refuse the command here, so a refused reference never reaches the tick
        check = getattr(self.law, "check_reference", None)
        if check is not None:
            try:
                check(r)
            except ValueError as exc:
                raise RuntimeCommandError(str(exc)) from None
        return r

    def _enter(self, mode: Mode) -> None:
        """Switch to ``mode``; every refusal is raised before anything changes."""
        if self.mode == Mode.EXPERIMENT:
            raise RuntimeCommandError("an experiment is running; cancel it first")
        if mode == Mode.OFF:
            self.driver.disable()
        else:
            if mode == Mode.CLOSED_LOOP and self.law is None:
                raise RuntimeCommandError("mode='closed_loop' needs a control law; none is set")
            self._enable()
            if mode == Mode.CLOSED_LOOP and self.mode != Mode.CLOSED_LOOP:
                self._law_reset_pending = True
        self._set_mode(mode)

    def handle(self, rid: int, name: str, args: dict[str, Any]) -> Any:
        """Apply one command; returns the reply payload or raises RuntimeCommandError."""
        if name == "set_mode":
            mode_name = args.get("mode")
            mode = _MODES.get(str(mode_name))
            if mode is None:
                raise RuntimeCommandError(
                    f"mode must be one of {sorted(_MODES)}, got {mode_name!r}"
                )
            self._enter(mode)
            return {"mode": mode.name.lower()}
        # with ``enter`` the value and the mode change are one command: every check of
        # both runs before anything changes, so a refusal leaves the setpoint as it was
        if name == "set_voltage":
            voltage_v = self._check_voltage(args.get("voltage_v"))
            if args.get("enter") and self.mode != Mode.VOLTAGE:
                self._enter(Mode.VOLTAGE)
            self.voltage_v = voltage_v
            return {"voltage_v": self.voltage_v, "mode": self.mode.name.lower()}
        if name == "set_reference":
            reference_deg = self._check_reference(args.get("reference_deg"))
            if args.get("enter") and self.mode != Mode.CLOSED_LOOP:
                self._enter(Mode.CLOSED_LOOP)
            self.reference_deg = reference_deg
            return {"reference_deg": self.reference_deg, "mode": self.mode.name.lower()}
        if name == "start_experiment":
            return self._start_experiment(rid, args.get("signal"), str(args.get("target")))
        if name == "cancel_experiment":
            if self.mode != Mode.EXPERIMENT:
                raise RuntimeCommandError("no experiment is running")
            prev = self._exp_prev
            self._finish_experiment("cancelled")
            if prev == Mode.OFF:
                self.driver.disable()
            self._set_mode(prev)
            return {"mode": prev.name.lower()}
        if name == "reset_fault":
            if args.get("clear_force"):
                # the watchdog's word is cleared here, in the loop's own thread, so a
                # reset that never reaches a stalled loop leaves the motor forced off
                self._hdr[L.H_FORCE_DISABLE] = 0
            if self.driver.forced:
                raise RuntimeCommandError("the watchdog's force-disable is still set")
            reset = getattr(self.driver.inner, "reset_fault", None)
            if callable(reset):
                reset()
            self.faults = 0
            self.fault_message = None
            self.fault_wall_time_s = None
            self._fault_ticks = 0
            self.safety.reset()
            self._hdr[L.H_FAULTS] = 0
            self._hdr[L.H_SAFETY_ASSUMED] = 0
            self._hdr[L.H_SAFETY_FIRST_TICK] = -1
            return {"faults": 0}
        if name == "set_decimation":
            d = int(args.get("decimation", 0))
            if d < 1:
                raise RuntimeCommandError(f"decimation must be >= 1, got {args.get('decimation')}")
            self.decimation = d
            self._dec_count = 0
            self._hdr[L.H_DECIMATION] = d
            return {"decimation": d}
        if name == "inject":
            return self._inject(args)
        if name == "status":
            return self.status()
        raise RuntimeCommandError(f"unknown command {name!r}")

    def check_law_change(self) -> None:
        """Raise RuntimeCommandError while the law runs (``set_law`` is refused then)."""
        if self.mode == Mode.CLOSED_LOOP or (
            self.mode == Mode.EXPERIMENT and not self._exp_target_voltage
        ):
            raise RuntimeCommandError("the law is running; switch to off or voltage first")

    def install_law(self, law: ControlLaw, factory: str) -> dict[str, Any]:
        """Make ``law`` the loop's law (refused while the current one runs)."""
        self.check_law_change()
        self.law = law
        self.law_version += 1
        return {"law": factory, "law_version": self.law_version}

    def _inject(self, args: dict[str, Any]) -> Any:
        method = str(args.get("method"))
        if method not in INJECTABLE:
            raise RuntimeCommandError(f"method must be one of {list(INJECTABLE)}, got {method!r}")
        target: Any = self.driver.inner
        if not hasattr(target, method) and hasattr(target, "sim"):
            target = target.sim
        fn = getattr(target, method, None)
        if fn is None:
            raise RuntimeCommandError(f"driver {type(target).__name__} has no {method}()")
        try:
            fn(*(args.get("args") or ()), **(args.get("kwargs") or {}))
        except (TypeError, ValueError) as exc:
            raise RuntimeCommandError(f"{method}: {exc}") from None
        return {"method": method}

    def status(self) -> dict[str, Any]:
        """The loop's state as a JSON-able dict."""
        exp = None
        if self.mode == Mode.EXPERIMENT:
            exp = {
                "target": "voltage" if self._exp_target_voltage else "reference",
                "k": self._exp_k,
                "n_samples": self._exp_n,
            }
        return {
            "mode": self.mode.name.lower(),
            "faults": self.faults,
            "fault_names": [f.name for f in RuntimeFault if f and self.faults & f],
            "fault_message": self.fault_message,
            "fault_wall_time_s": self.fault_wall_time_s,
            "assumed_faults": [
                f.name for f in RuntimeFault if f and runtime_fault_bits(self.safety.assumed) & f
            ],
            "voltage_v": self.voltage_v,
            "reference_deg": None if math.isnan(self.reference_deg) else self.reference_deg,
            "tick": self.tick_index,
            "seq": self.seq,
            "decimation": self.decimation,
            "driver_enabled": self.driver.enabled,
            "has_law": self.law is not None,
            "law_version": self.law_version,
            "experiment": exp,
        }
