"""``throttlelab can dump``: decoded lines, JSON, the demo, bad arguments."""

from __future__ import annotations

import json
import threading

import can
import pytest

from app.cli import main
from app.commands.can import FramePrinter
from hardware.can.codec import Command, ThrottleCodec
from hardware.can.crc import crc8_sae_j1850
from hardware.can.virtual import virtual_channel_name


def test_demo_dumps_both_frames_decoded(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["can", "dump", "--demo", "--count", "12"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 12
    names = [line.split()[2] for line in lines]
    assert names[:2] == ["ThrottleStatus", "ThrottleCommand"]  # box's initial status first
    assert set(names) == {"ThrottleStatus", "ThrottleCommand"}
    assert all("CRC ok" in line for line in lines)
    assert all("counter ok" in line for line in lines[2:])
    assert "MotorVoltage=1.6 V" in lines[1] and "MotorEnable=on" in lines[1]
    assert "Sensor1Raw=" in lines[0] and "BoxFault=none" in lines[0]


def test_demo_json_lines_carry_the_right_crc(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["can", "dump", "--demo", "--json"]) == 0
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(records) == 20  # the demo's default count
    data_ids = {0x100: 0x1C01, 0x101: 0x1C02}
    for rec in records:
        data = bytes.fromhex(rec["data"])
        did = data_ids[rec["id"]]
        # independent of the codec: CRC-8 over data id (low byte first) and bytes 1..7
        assert data[0] == crc8_sae_j1850(bytes([did & 0xFF, did >> 8]) + data[1:])
        assert rec["crc_ok"] is True and rec["signals"]["CRC"] == data[0]
        assert rec["signals"]["AliveCounter"] == data[1] & 0x0F
    assert [r["t_s"] for r in records[::2]] == pytest.approx([k * 0.001 for k in range(10)])


def test_printer_flags_bad_crc_counter_jump_and_unknown_ids() -> None:
    codec = ThrottleCodec()
    printer = FramePrinter(codec)

    def frame(counter: int, corrupt: bool = False, frame_id: int = 0x100) -> can.Message:
        data = bytearray(codec.encode_command(Command(counter, True, -1.25)))
        if corrupt:
            data[2] ^= 0x01
        return can.Message(arbitration_id=frame_id, data=bytes(data), is_extended_id=False)

    assert printer.line(frame(14)).endswith("[CRC ok, counter --]")
    assert printer.line(frame(15)).endswith("[CRC ok, counter ok]")
    assert printer.line(frame(0)).endswith("[CRC ok, counter ok]")  # wraps mod 16
    assert printer.line(frame(2)).endswith("[CRC ok, counter JUMP]")
    assert "CRC BAD" in printer.line(frame(3, corrupt=True))
    assert "MotorVoltage=-1.25 V" in printer.line(frame(4))
    assert "not in the DBC" in printer.line(frame(5, frame_id=0x7AB))


def test_live_dump_on_a_virtual_channel(capsys: pytest.CaptureFixture[str]) -> None:
    codec = ThrottleCodec()
    channel = virtual_channel_name("dump")
    stop = threading.Event()

    def sender() -> None:
        bus = can.Bus(interface="virtual", channel=channel)
        k = 0
        while not stop.wait(0.002):
            data = codec.encode_command(Command(k % 16, True, 0.5))
            bus.send(can.Message(arbitration_id=0x100, data=data, is_extended_id=False))
            k += 1
        bus.shutdown()

    thread = threading.Thread(target=sender, daemon=True)
    thread.start()
    try:
        argv = ["can", "dump", "--interface", "virtual", "--channel", channel, "--count", "5"]
        assert main([*argv, "--idle-timeout", "5"]) == 0
    finally:
        stop.set()
        thread.join(5)
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 5
    assert all("ThrottleCommand" in x and "CRC ok" in x for x in lines)
    assert all("counter ok" in x for x in lines[1:])


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--count", "0"], "--count"),
        (["--count", "many"], "--count"),
        (["--bitrate", "-5"], "--bitrate"),
        (["--bitrate", "fast"], "--bitrate"),
        (["--idle-timeout", "soon"], "--idle-timeout"),
        (["--interface", "no-such-interface"], "--interface"),
        (["--demo", "--channel", "can0"], "--demo"),
        (["--demo-fault", "crc"], "--demo-fault"),
        (["--demo", "--demo-fault", "melt"], "--demo-fault"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], names: str
) -> None:
    assert main(["can", "dump", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and names in err[0]


def test_demo_fault_crc_shows_the_box_and_driver_going_safe(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["can", "dump", "--demo", "--demo-fault", "crc", "--count", "20"]) == 0
    lines = capsys.readouterr().out.splitlines()
    commands = [x for x in lines if "ThrottleCommand" in x]
    statuses = [x for x in lines if "ThrottleStatus" in x]
    assert "CRC BAD" in commands[5] and all("CRC ok" in x for x in commands[6:])
    assert all("BoxFault=none" in x for x in statuses[:6])  # status k: after command k-1
    assert all("BoxFault=crc" in x and "MotorEnabled=off" in x for x in statuses[6:])
    assert all("MotorEnable=off" in x for x in commands[6:])  # the driver latched too


def test_demo_fault_stop_times_the_box_out(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["can", "dump", "--demo", "--demo-fault", "stop", "--count", "14"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert sum("ThrottleCommand" in x for x in lines) == 5  # commands 0..4 only
    statuses = [x for x in lines if "ThrottleStatus" in x]
    # commands 5, 6, 7 missing: the box is off after the third (status 8 says so)
    assert all("BoxFault=none" in x for x in statuses[:8])
    assert all("BoxFault=timeout" in x for x in statuses[8:])
