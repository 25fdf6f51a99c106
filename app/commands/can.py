"""``throttlelab can dump``: bench frames decoded live with the DBC, like candump with names.

One line per frame: timestamp, identifier, message name, decoded signals, and whether the
CRC and the alive-counter step are right. ``--demo`` runs a simulated bench box and the
CAN driver on python-can's virtual bus and dumps their traffic, so the format can be seen
without hardware. Without ``--interface``/``--channel``, python-can configures itself
(``CAN_INTERFACE``, ``CAN_CHANNEL``, ``CAN_BITRATE``, its config file).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterator
from typing import Any, TextIO

import can

from app.cli import CliError
from hardware.can.codec import COUNTER_MODULO, CodecError, ThrottleCodec

DEMO_FRAMES = 20
DEMO_FAULTS = ("none", "crc", "counter", "drop", "late", "stop")


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "can", help="the CAN bench interface", description="The CAN bench interface."
    )
    sub = parser.add_subparsers(dest="can_command", required=True, metavar="SUBCOMMAND")
    dump = sub.add_parser(
        "dump",
        help="decode bench frames live with the DBC",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    dump.add_argument("--interface", help="python-can interface (socketcan, pcan, vector, ...)")
    dump.add_argument("--channel", help="python-can channel (can0, PCAN_USBBUS1, ...)")
    dump.add_argument("--bitrate", help="bit rate [bit/s] (default: the interface's)")
    dump.add_argument(
        "--count", help=f"stop after N frames (default: forever; {DEMO_FRAMES} with --demo)"
    )
    dump.add_argument("--idle-timeout", help="stop after this many seconds without a frame")
    dump.add_argument("--json", action="store_true", help="one JSON object per line")
    dump.add_argument(
        "--demo", action="store_true", help="dump a simulated box and driver on the virtual bus"
    )
    dump.add_argument(
        "--demo-fault",
        help=f"with --demo, inject a bus fault on command frame 5: {', '.join(DEMO_FAULTS)}",
    )
    dump.set_defaults(func=dump_command)


def _count(text: str | None, default: int | None) -> int | None:
    if text is None:
        return default
    try:
        value = int(text)
    except ValueError:
        raise CliError(f"--count must be a whole number of frames, got {text!r}") from None
    if value < 1:
        raise CliError(f"--count must be >= 1, got {value}")
    return value


def _positive(text: str | None, name: str, kind: Callable[[str], float]) -> float | None:
    if text is None:
        return None
    try:
        value = kind(text)
    except ValueError:
        raise CliError(f"{name} must be a number, got {text!r}") from None
    if not value > 0 or math.isinf(value):
        raise CliError(f"{name} must be positive, got {text}")
    return value


def dump_command(args: argparse.Namespace, out: TextIO | None = None) -> int:
    out = out or sys.stdout
    count = _count(args.count, DEMO_FRAMES if args.demo else None)
    bitrate = _positive(args.bitrate, "--bitrate", int)
    idle_s = _positive(args.idle_timeout, "--idle-timeout", float)
    codec = ThrottleCodec()
    fault = getattr(args, "demo_fault", None)
    if fault is not None and (not args.demo or fault not in DEMO_FAULTS):
        raise CliError(f"--demo-fault must be one of {', '.join(DEMO_FAULTS)} with --demo")
    if args.demo:
        if args.interface or args.channel or args.bitrate:
            raise CliError(
                "--demo runs on its own virtual bus; drop --interface/--channel/--bitrate"
            )
        frames: Iterator[can.Message] = _demo_frames(fault or "none")
    else:
        config: dict[str, Any] = {}
        if args.interface:
            config["interface"] = args.interface
        if args.channel:
            config["channel"] = args.channel
        if bitrate:
            config["bitrate"] = int(bitrate)
        frames = _live_frames(config, idle_s)
    printer = FramePrinter(codec, as_json=args.json)
    n = 0
    try:
        for msg in frames:
            print(printer.line(msg), file=out, flush=True)
            n += 1
            if count is not None and n >= count:
                break
    except KeyboardInterrupt:
        pass
    finally:
        close = getattr(frames, "close", None)
        if close is not None:
            close()
    return 0


class FramePrinter:
    """Formats received frames; remembers each identifier's last alive counter."""

    def __init__(self, codec: ThrottleCodec, as_json: bool = False) -> None:
        self.codec = codec
        self.as_json = as_json
        self._counters: dict[int, int] = {}

    def record(self, msg: can.Message) -> dict[str, Any]:
        rec: dict[str, Any] = {
            "t_s": round(float(msg.timestamp), 6),
            "id": msg.arbitration_id,
            "data": bytes(msg.data).hex(),
        }
        try:
            frame = self.codec.decode_frame(msg.arbitration_id, msg.data)
        except CodecError as exc:
            rec.update(name=None, error=str(exc))
            return rec
        last = self._counters.get(msg.arbitration_id)
        self._counters[msg.arbitration_id] = frame.alive_counter
        counter_ok = None if last is None else frame.alive_counter == (last + 1) % COUNTER_MODULO
        signals = {
            k: (str(v) if not isinstance(v, int | float) else v) for k, v in frame.signals.items()
        }
        rec.update(name=frame.name, signals=signals, crc_ok=frame.crc_ok, counter_ok=counter_ok)
        return rec

    def line(self, msg: can.Message) -> str:
        rec = self.record(msg)
        if self.as_json:
            return json.dumps(rec, sort_keys=False)
        head = f"{rec['t_s']:12.6f}  {rec['id']:03X}"
        if rec["name"] is None:
            return f"{head}  {'?':<15}  [{len(msg.data)}] {rec['data']}  (not in the DBC)"
        message = self.codec.database.get_message_by_frame_id(msg.arbitration_id)
        units = {s.name: s.unit or "" for s in message.signals}
        parts = []
        for name, value in rec["signals"].items():
            if name == "CRC":
                continue
            text = f"{value:g}" if isinstance(value, float) else str(value)
            unit = units[name]
            parts.append(f"{name}={text} {unit}" if unit else f"{name}={text}")
        crc = "CRC ok" if rec["crc_ok"] else "CRC BAD"
        counter = {None: "counter --", True: "counter ok", False: "counter JUMP"}[rec["counter_ok"]]
        return f"{head}  {rec['name']:<15}  {' '.join(parts)}  [{crc}, {counter}]"


def _live_frames(config: dict[str, Any], idle_s: float | None) -> Iterator[can.Message]:
    try:
        bus = can.Bus(**config)
    except (can.CanInterfaceNotImplementedError, ValueError, ImportError) as exc:
        name = "--interface" if "interface" in config or "nterface" in str(exc) else "--channel"
        raise CliError(f"{name}: cannot open the CAN bus: {exc}") from None
    except (can.CanError, OSError) as exc:
        raise CliError(f"--channel: cannot open the CAN bus: {exc}") from None
    try:
        while True:
            msg = bus.recv(timeout=idle_s if idle_s is not None else 0.5)
            if msg is None:
                if idle_s is not None:
                    return
                continue
            if msg.is_error_frame or msg.is_remote_frame:
                continue
            yield msg
    finally:
        bus.shutdown()


def _demo_frames(fault: str) -> Iterator[can.Message]:
    """A simulated box and driver running a small voltage programme, seen by a sniffer."""
    from hardware.can.inject import FaultPlan, FaultyBus
    from hardware.can.virtual import make_simulated_can_pair, open_virtual_bus, virtual_channel_name

    plans = {
        "none": None,
        "crc": FaultPlan(corrupt={5}),
        "counter": FaultPlan(counter_jump={5: 3}),
        "drop": FaultPlan(drop={5}),
        "late": FaultPlan(delay_from=(5, 2)),
        "stop": FaultPlan(stop_after=5),
    }
    plan = plans[fault]
    channel = virtual_channel_name("demo")
    sniffer = open_virtual_bus(channel)
    driver, _ = make_simulated_can_pair(
        "nominal",
        seed=0,
        channel=channel,
        driver_bus_wrapper=None if plan is None else (lambda bus: FaultyBus(bus, plan)),
    )
    try:
        k = 0
        while True:
            while (msg := sniffer.recv(timeout=0.0)) is not None:
                yield msg
            driver.read()
            driver.write(1.6 if (k // 200) % 2 == 0 else -1.8)
            driver.step()
            k += 1
    finally:
        driver.close()
        sniffer.shutdown()
