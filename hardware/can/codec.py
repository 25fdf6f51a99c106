"""Encode and decode the bench frames with the project's DBC (``throttle.dbc``).

Two 8-byte classic-CAN frames, 1 kHz each way, Intel byte order (the DBC holds the
same layout in its ``CM_`` comments, for engineers' own tools):

``ThrottleCommand`` (0x100, ThrottleLab → bench box, E2E data id 0x1C01)::

    byte 0      CRC-8 SAE J1850 over [0x01, 0x1C, bytes 1..7]
    byte 1      bits 0-3 AliveCounter, bit 4 MotorEnable, bit 5 FaultReset, bits 6-7 0
    bytes 2-3   MotorVoltage, int16, 1 mV/bit, -16 V … +16 V
    bytes 4-7   0

``ThrottleStatus`` (0x101, bench box → ThrottleLab, E2E data id 0x1C02)::

    byte 0      CRC-8 SAE J1850 over [0x02, 0x1C, bytes 1..7]
    byte 1      bits 0-3 AliveCounter, bit 4 Sensor1OutOfRange, bit 5 Sensor2OutOfRange,
                bit 6 Overcurrent, bit 7 SupplyLow
    bits 16-27  Sensor1Raw, 12-bit ADC counts
    bits 28-39  Sensor2Raw, 12-bit ADC counts
    bits 40-52  MotorCurrent, int13, 2 mA/bit (±8.19 A)
    bits 53-60  SupplyVoltage, uint8, 100 mV/bit (0 … 25.5 V)
    bits 61-62  BoxFault: 0 none, 1 crc, 2 counter, 3 timeout (the box's latched bus fault)
    bit 63      MotorEnabled

The data ids, identifiers, scalings and limits are read from the DBC, so the file is
the single source of truth; the encoder fills in the CRC.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from importlib import resources
from typing import Any

import cantools
from cantools.database.can import Database, Message

from hardware.base import FaultFlag
from hardware.can.crc import frame_crc

DBC_NAME = "throttle.dbc"
COMMAND = "ThrottleCommand"
STATUS = "ThrottleStatus"
COUNTER_MODULO = 16


class CodecError(ValueError):
    """A value that does not fit its signal, or a frame that is not a bench frame."""


class BoxFault(enum.IntEnum):
    """The bench box's latched bus fault, as sent in ``ThrottleStatus.BoxFault``."""

    NONE = 0
    CRC = 1
    COUNTER = 2
    TIMEOUT = 3

    @property
    def flag(self) -> FaultFlag:
        """The driver fault bit that stands for this box fault."""
        return _BOX_FAULT_FLAGS[self]


_BOX_FAULT_FLAGS = {
    BoxFault.NONE: FaultFlag.NONE,
    BoxFault.CRC: FaultFlag.BUS_CRC,
    BoxFault.COUNTER: FaultFlag.BUS_COUNTER,
    BoxFault.TIMEOUT: FaultFlag.BUS_TIMEOUT,
}

_STATUS_FAULT_BITS = (
    ("Sensor1OutOfRange", FaultFlag.SENSOR1_OUT_OF_RANGE),
    ("Sensor2OutOfRange", FaultFlag.SENSOR2_OUT_OF_RANGE),
    ("Overcurrent", FaultFlag.OVERCURRENT),
    ("SupplyLow", FaultFlag.SUPPLY_LOW),
)

#: the unit faults the status frame carries (the rest are bus/driver faults)
STATUS_FAULTS = FaultFlag.NONE
for _name, _flag in _STATUS_FAULT_BITS:
    STATUS_FAULTS |= _flag


@dataclass(frozen=True, slots=True)
class Command:
    """One ``ThrottleCommand`` frame's content."""

    alive_counter: int
    motor_enable: bool
    motor_voltage_v: float
    fault_reset: bool = False


@dataclass(frozen=True, slots=True)
class Status:
    """One ``ThrottleStatus`` frame's content."""

    alive_counter: int
    sensor1_raw: int
    sensor2_raw: int
    motor_current_a: float
    supply_v: float
    unit_faults: FaultFlag = FaultFlag.NONE
    box_fault: BoxFault = BoxFault.NONE
    motor_enabled: bool = True


@dataclass(frozen=True, slots=True)
class DecodedFrame:
    """A received bench frame: its message name, physical signal values and checks."""

    name: str
    signals: dict[str, Any]
    crc_ok: bool
    alive_counter: int


def dbc_path() -> str:
    """Path of the project's DBC file (inside the installed package)."""
    return str(resources.files("hardware.can").joinpath(DBC_NAME))


def load_database(path: str | None = None) -> Database:
    """The bench DBC, parsed with cantools (strict: overlapping signals are an error)."""
    db = cantools.database.load_file(path or dbc_path(), strict=True)
    if not isinstance(db, Database):  # pragma: no cover - a .dbc is always a CAN database
        raise CodecError(f"{path or dbc_path()} is not a CAN database")
    return db


class ThrottleCodec:
    """Encoder/decoder of the two bench frames, configured from the DBC.

    Parameters
    ----------
    path : DBC file; default the project's ``throttle.dbc``
    """

    def __init__(self, path: str | None = None) -> None:
        self.database = load_database(path)
        self.command_message = self.database.get_message_by_name(COMMAND)
        self.status_message = self.database.get_message_by_name(STATUS)
        self.command_id: int = self.command_message.frame_id
        self.status_id: int = self.status_message.frame_id
        self.period_s = 1e-3 * float(self.command_message.cycle_time or 1)
        self._data_ids = {m.frame_id: _data_id(m) for m in self.database.messages}
        self._layouts = {m.frame_id: _Layout(m) for m in self.database.messages}
        self._by_id = {m.frame_id: m for m in self.database.messages}
        for m in (self.command_message, self.status_message):
            _check_protected_layout(m)

    def data_id(self, frame_id: int) -> int:
        return self._data_ids[frame_id]

    # --- command -------------------------------------------------------------------
    def encode_command(self, command: Command) -> bytes:
        """The 8 data bytes of a command frame, CRC filled in."""
        return self._encode(
            self.command_message,
            {
                "CRC": 0,
                "AliveCounter": command.alive_counter,
                "MotorEnable": int(command.motor_enable),
                "FaultReset": int(command.fault_reset),
                "MotorVoltage": command.motor_voltage_v,
            },
        )

    def decode_command(self, data: bytes | bytearray) -> tuple[Command, bool]:
        """The command in ``data`` and whether its CRC is right."""
        s, crc_ok = self._decode(self.command_message, data)
        cmd = Command(
            alive_counter=int(s["AliveCounter"]),
            motor_enable=bool(s["MotorEnable"]),
            motor_voltage_v=float(s["MotorVoltage"]),
            fault_reset=bool(s["FaultReset"]),
        )
        return cmd, crc_ok

    # --- status --------------------------------------------------------------------
    def encode_status(self, status: Status) -> bytes:
        """The 8 data bytes of a status frame, CRC filled in."""
        signals: dict[str, Any] = {
            "CRC": 0,
            "AliveCounter": status.alive_counter,
            "Sensor1Raw": status.sensor1_raw,
            "Sensor2Raw": status.sensor2_raw,
            "MotorCurrent": status.motor_current_a,
            "SupplyVoltage": status.supply_v,
            "BoxFault": int(status.box_fault),
            "MotorEnabled": int(status.motor_enabled),
        }
        for name, flag in _STATUS_FAULT_BITS:
            signals[name] = int(bool(status.unit_faults & flag))
        return self._encode(self.status_message, signals)

    def decode_status(self, data: bytes | bytearray) -> tuple[Status, bool]:
        """The status in ``data`` and whether its CRC is right."""
        s, crc_ok = self._decode(self.status_message, data)
        faults = FaultFlag.NONE
        for name, flag in _STATUS_FAULT_BITS:
            if s[name]:
                faults |= flag
        status = Status(
            alive_counter=int(s["AliveCounter"]),
            sensor1_raw=int(s["Sensor1Raw"]),
            sensor2_raw=int(s["Sensor2Raw"]),
            motor_current_a=float(s["MotorCurrent"]),
            supply_v=float(s["SupplyVoltage"]),
            unit_faults=faults,
            box_fault=BoxFault(int(s["BoxFault"])),
            motor_enabled=bool(s["MotorEnabled"]),
        )
        return status, crc_ok

    # --- any frame (for dumps) -----------------------------------------------------
    def is_bench_frame(self, frame_id: int) -> bool:
        return frame_id in self._by_id

    def decode_frame(self, frame_id: int, data: bytes | bytearray) -> DecodedFrame:
        """Decode any frame of the DBC by identifier (``CodecError`` if unknown)."""
        message = self._by_id.get(frame_id)
        if message is None:
            raise CodecError(f"frame id 0x{frame_id:X} is not in {DBC_NAME}")
        signals, crc_ok = self._decode(message, data, choices=True)
        return DecodedFrame(message.name, signals, crc_ok, int(data[1]) & 0x0F)

    def protect(self, frame_id: int, data: bytes | bytearray) -> bytes:
        """``data`` with byte 0 replaced by the right CRC (e.g. after editing a frame)."""
        out = bytearray(data)
        out[0] = frame_crc(self._data_ids[frame_id], out)
        return bytes(out)

    # --- internals -----------------------------------------------------------------
    def _encode(self, message: Message, signals: dict[str, Any]) -> bytes:
        raw = bytearray(self._layouts[message.frame_id].pack(signals))
        raw[0] = frame_crc(self._data_ids[message.frame_id], raw)
        return bytes(raw)

    def _decode(
        self, message: Message, data: bytes | bytearray, choices: bool = False
    ) -> tuple[dict[str, Any], bool]:
        if len(data) != message.length:
            raise CodecError(
                f"{message.name}: expected {message.length} data bytes, got {len(data)}"
            )
        if choices:
            decoded = message.decode(bytes(data), decode_choices=True, scaling=True)
            if not isinstance(decoded, dict):  # pragma: no cover - never a container
                raise CodecError(f"{message.name}: unexpected container frame")
            values = dict(decoded)
        else:
            values = self._layouts[message.frame_id].unpack(data)
        crc_ok = frame_crc(self._data_ids[message.frame_id], data) == data[0]
        return values, crc_ok


class _Layout:
    """A fast packer for one message's signals (Intel byte order, no multiplexing).

    cantools reads the DBC; this turns its signal definitions into shifts and masks so
    the 1 kHz hot path does not pay for cantools' general encoder (the tests check both
    agree). Values are rounded to the nearest step and refused outside the DBC's range.
    """

    def __init__(self, message: Message) -> None:
        self.name = message.name
        self.length = message.length
        self.signals: list[tuple[str, int, int, bool, float, float, float, float, bool]] = []
        for sig in message.signals:
            if sig.byte_order != "little_endian" or sig.multiplexer_ids:
                raise CodecError(f"{message.name}.{sig.name}: only Intel, plain signals")
            integer = float(sig.scale).is_integer() and float(sig.offset).is_integer()
            lo = -math.inf if sig.minimum is None else float(sig.minimum)
            hi = math.inf if sig.maximum is None else float(sig.maximum)
            self.signals.append(
                (
                    sig.name,
                    sig.start,
                    sig.length,
                    sig.is_signed,
                    float(sig.scale),
                    float(sig.offset),
                    lo,
                    hi,
                    integer,
                )
            )

    def pack(self, values: dict[str, Any]) -> bytes:
        word = 0
        for name, start, length, signed, scale, offset, lo, hi, _ in self.signals:
            try:
                value = float(values[name])
            except KeyError:
                raise CodecError(f"{self.name}: signal {name} is missing") from None
            if not lo <= value <= hi:
                raise CodecError(f"{self.name}.{name}={value} is outside its range [{lo}, {hi}]")
            raw = round((value - offset) / scale)
            top = 1 << length
            if signed:
                if not -(top >> 1) <= raw < (top >> 1):
                    raise CodecError(f"{self.name}.{name}={value} does not fit {length} bits")
                raw &= top - 1
            elif not 0 <= raw < top:
                raise CodecError(f"{self.name}.{name}={value} does not fit {length} bits")
            word |= raw << start
        return word.to_bytes(self.length, "little")

    def unpack(self, data: bytes | bytearray) -> dict[str, Any]:
        word = int.from_bytes(data, "little")
        out: dict[str, Any] = {}
        for name, start, length, signed, scale, offset, _, _, integer in self.signals:
            raw = (word >> start) & ((1 << length) - 1)
            if signed and raw >> (length - 1):
                raw -= 1 << length
            out[name] = int(raw * scale + offset) if integer else raw * scale + offset
        return out


def _data_id(message: Message) -> int:
    attributes = message.dbc.attributes if message.dbc is not None else {}
    attr = attributes.get("E2E_DataID")
    if attr is None:
        raise CodecError(f"{message.name} has no E2E_DataID attribute in {DBC_NAME}")
    return int(attr.value)


def _check_protected_layout(message: Message) -> None:
    crc = message.get_signal_by_name("CRC")
    counter = message.get_signal_by_name("AliveCounter")
    if (crc.start, crc.length, counter.start, counter.length) != (0, 8, 8, 4):
        raise CodecError(f"{message.name}: CRC must be byte 0 and AliveCounter bits 8-11")
