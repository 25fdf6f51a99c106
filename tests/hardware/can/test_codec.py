"""The DBC and the codec: layout, limits, resolution boundaries, agreement with cantools."""

import random
from typing import Any, cast

import cantools
import pytest

from hardware.base import FaultFlag
from hardware.can.codec import BoxFault, CodecError, Command, Status, ThrottleCodec, dbc_path
from hardware.can.crc import crc8_sae_j1850


@pytest.fixture(scope="module")
def codec() -> ThrottleCodec:
    return ThrottleCodec()


def test_dbc_opens_in_cantools_with_the_documented_frames() -> None:
    db = cast(Any, cantools.database.load_file(dbc_path(), strict=True))
    cmd = db.get_message_by_name("ThrottleCommand")
    st = db.get_message_by_name("ThrottleStatus")
    assert (cmd.frame_id, st.frame_id) == (0x100, 0x101)
    assert cmd.length == st.length == 8  # classic CAN
    assert not cmd.is_extended_frame and not st.is_extended_frame
    assert cmd.cycle_time == st.cycle_time == 1  # 1 kHz each way
    assert cmd.dbc.attributes["E2E_DataID"].value == 0x1C01
    assert st.dbc.attributes["E2E_DataID"].value == 0x1C02
    assert db.dbc.attributes["Baudrate"].value >= 500_000
    assert "byte 0 CRC" in cmd.comment and "byte 0 CRC" in st.comment
    for m in (cmd, st):  # every signal documented
        assert all(s.comment for s in m.signals)
        bits = sorted(b for s in m.signals for b in range(s.start, s.start + s.length))
        assert len(bits) == len(set(bits))  # no overlap
    v = cmd.get_signal_by_name("MotorVoltage")
    assert (v.is_signed, v.scale, v.minimum, v.maximum) == (True, 0.001, -16, 16)
    for name in ("Sensor1Raw", "Sensor2Raw"):
        s = st.get_signal_by_name(name)
        assert (s.length, s.minimum, s.maximum) == (12, 0, 4095)


def test_crc_slot_holds_the_crc_of_data_id_and_payload(codec: ThrottleCodec) -> None:
    data = codec.encode_command(Command(5, True, 1.234))
    assert data[0] == crc8_sae_j1850(bytes([0x01, 0x1C]) + data[1:])
    assert data[1] & 0x0F == 5 and data[1] & 0x10  # counter and enable bit in byte 1
    assert int.from_bytes(data[2:4], "little", signed=True) == 1234  # 1 mV per bit
    assert data[4:] == bytes(4)


def test_status_byte_layout_matches_the_docstring(codec: ThrottleCodec) -> None:
    st = Status(
        alive_counter=0xA,
        sensor1_raw=0xABC,
        sensor2_raw=0x123,
        motor_current_a=-0.002,
        supply_v=13.5,
        unit_faults=FaultFlag.OVERCURRENT,
        box_fault=BoxFault.TIMEOUT,
        motor_enabled=True,
    )
    data = codec.encode_status(st)
    word = int.from_bytes(data, "little")
    assert data[1] == 0x4A  # counter 0xA, bit 6 Overcurrent
    assert (word >> 16) & 0xFFF == 0xABC
    assert (word >> 28) & 0xFFF == 0x123
    assert (word >> 40) & 0x1FFF == 0x1FFF  # -1 LSB, 13-bit two's complement
    assert (word >> 53) & 0xFF == 135  # 13.5 V at 100 mV per bit
    assert (word >> 61) & 0x3 == 3 and word >> 63 == 1


@pytest.mark.parametrize(
    "voltage_v", [-16.0, -15.999, -12.0, -0.001, 0.0, 0.001, 1.05, -1.2, 12.0, 15.999, 16.0]
)
@pytest.mark.parametrize("counter", [0, 1, 14, 15])
def test_command_round_trip_at_limits(codec: ThrottleCodec, voltage_v: float, counter: int) -> None:
    for enable in (False, True):
        for reset in (False, True):
            cmd = Command(counter, enable, voltage_v, reset)
            back, ok = codec.decode_command(codec.encode_command(cmd))
            assert ok
            assert back.alive_counter == counter
            assert back.motor_enable is enable and back.fault_reset is reset
            assert back.motor_voltage_v == pytest.approx(voltage_v, abs=1e-12)


@pytest.mark.parametrize(
    ("sent_v", "received_v"),
    [
        (0.00049, 0.0),
        (0.00051, 0.001),
        (-0.00049, 0.0),
        (-0.00051, -0.001),
        (1.2344, 1.234),
        (1.2346, 1.235),
        (15.9996, 16.0),
    ],
)
def test_command_voltage_rounds_to_the_nearest_millivolt(
    codec: ThrottleCodec, sent_v: float, received_v: float
) -> None:
    back, _ = codec.decode_command(codec.encode_command(Command(0, True, sent_v)))
    assert back.motor_voltage_v == pytest.approx(received_v, abs=1e-12)


@pytest.mark.parametrize("bad_v", [-16.001, 16.001, float("inf")])
def test_command_voltage_outside_the_dbc_range_is_refused(
    codec: ThrottleCodec, bad_v: float
) -> None:
    with pytest.raises(CodecError, match="MotorVoltage"):
        codec.encode_command(Command(0, True, bad_v))


def test_counter_outside_4_bits_is_refused(codec: ThrottleCodec) -> None:
    with pytest.raises(CodecError, match="AliveCounter"):
        codec.encode_command(Command(16, True, 0.0))


_LIMITS: dict[str, list[float]] = {
    "sensor1_raw": [0, 1, 2047, 2048, 4094, 4095],
    "sensor2_raw": [0, 1, 2047, 2048, 4094, 4095],
    "motor_current_a": [-8.192, -8.19, -5.0, -0.002, 0.0, 0.002, 5.0, 8.188, 8.19],
    "supply_v": [0.0, 0.1, 9.0, 13.5, 25.4, 25.5],
}


@pytest.mark.parametrize("field", sorted(_LIMITS))
def test_status_round_trip_at_limits(codec: ThrottleCodec, field: str) -> None:
    base: dict[str, float] = dict(
        alive_counter=7, sensor1_raw=1000, sensor2_raw=3000, motor_current_a=0.5, supply_v=13.5
    )
    for value in _LIMITS[field]:
        st = Status(**{**base, field: value})  # type: ignore[arg-type]
        back, ok = codec.decode_status(codec.encode_status(st))
        assert ok
        assert getattr(back, field) == pytest.approx(value, abs=1e-9)
        for other in base:
            if other != field:
                assert getattr(back, other) == pytest.approx(getattr(st, other), abs=1e-9)


@pytest.mark.parametrize(
    ("field", "sent", "received"),
    [
        ("motor_current_a", 0.00099, 0.0),
        ("motor_current_a", 0.00101, 0.002),
        ("motor_current_a", -0.00101, -0.002),
        ("supply_v", 13.549, 13.5),
        ("supply_v", 13.551, 13.6),
    ],
)
def test_status_rounds_to_the_nearest_step(
    codec: ThrottleCodec, field: str, sent: float, received: float
) -> None:
    st = Status(alive_counter=0, sensor1_raw=0, sensor2_raw=0, motor_current_a=0.0, supply_v=0.0)
    st = Status(**{**{k: getattr(st, k) for k in Status.__slots__}, field: sent})  # type: ignore[arg-type]
    back, _ = codec.decode_status(codec.encode_status(st))
    assert getattr(back, field) == pytest.approx(received, abs=1e-9)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("sensor1_raw", 4096),
        ("sensor2_raw", -1),
        ("motor_current_a", 8.2),
        ("supply_v", 25.6),
        ("supply_v", -0.1),
    ],
)
def test_status_values_outside_range_are_refused(
    codec: ThrottleCodec, field: str, value: float
) -> None:
    st = Status(alive_counter=0, sensor1_raw=0, sensor2_raw=0, motor_current_a=0.0, supply_v=0.0)
    kw = {k: getattr(st, k) for k in Status.__slots__}
    with pytest.raises(CodecError):
        codec.encode_status(Status(**{**kw, field: value}))  # type: ignore[arg-type]


def test_every_fault_bit_and_box_fault_round_trips(codec: ThrottleCodec) -> None:
    bits = [
        FaultFlag.SENSOR1_OUT_OF_RANGE,
        FaultFlag.SENSOR2_OUT_OF_RANGE,
        FaultFlag.OVERCURRENT,
        FaultFlag.SUPPLY_LOW,
    ]
    for mask in range(16):
        faults = FaultFlag.NONE
        for i, b in enumerate(bits):
            if mask >> i & 1:
                faults |= b
        for box in BoxFault:
            for enabled in (False, True):
                st = Status(3, 10, 20, 0.1, 12.0, faults, box, enabled)
                back, ok = codec.decode_status(codec.encode_status(st))
                assert ok and back == Status(3, 10, 20, 0.1, 12.0, faults, box, enabled)


def _ref_decode(message: Any, data: bytes) -> dict[str, Any]:
    return cast(dict[str, Any], dict(message.decode(data, decode_choices=False)))


_FAULT_CHOICES = [
    FaultFlag.NONE,
    FaultFlag.SENSOR1_OUT_OF_RANGE,
    FaultFlag.SENSOR2_OUT_OF_RANGE | FaultFlag.SUPPLY_LOW,
    FaultFlag.OVERCURRENT,
]


def test_fast_codec_agrees_with_cantools(codec: ThrottleCodec) -> None:
    db = cast(Any, cantools.database.load_file(dbc_path()))
    rng = random.Random(1)
    cmd_msg = db.get_message_by_name("ThrottleCommand")
    st_msg = db.get_message_by_name("ThrottleStatus")
    for _ in range(300):
        cmd = Command(
            rng.randrange(16),
            rng.random() < 0.5,
            rng.randrange(-16000, 16001) / 1000,
            rng.random() < 0.5,
        )
        data = codec.encode_command(cmd)
        ref = _ref_decode(cmd_msg, data)
        assert ref["MotorVoltage"] == pytest.approx(cmd.motor_voltage_v, abs=1e-12)
        assert ref["AliveCounter"] == cmd.alive_counter and ref["CRC"] == data[0]
        again = cmd_msg.encode({**ref, "CRC": data[0]})
        assert again == data
        st = Status(
            rng.randrange(16),
            rng.randrange(4096),
            rng.randrange(4096),
            rng.randrange(-4096, 4096) * 0.002,
            rng.randrange(256) * 0.1,
            rng.choice(_FAULT_CHOICES),
            BoxFault(rng.randrange(4)),
            rng.random() < 0.5,
        )
        data = codec.encode_status(st)
        ref = _ref_decode(st_msg, data)
        assert ref["Sensor1Raw"] == st.sensor1_raw and ref["Sensor2Raw"] == st.sensor2_raw
        assert ref["MotorCurrent"] == pytest.approx(st.motor_current_a, abs=1e-9)
        assert ref["SupplyVoltage"] == pytest.approx(st.supply_v, abs=1e-9)
        assert ref["Overcurrent"] == bool(st.unit_faults & FaultFlag.OVERCURRENT)
        assert ref["SupplyLow"] == bool(st.unit_faults & FaultFlag.SUPPLY_LOW)
        assert ref["BoxFault"] == st.box_fault and ref["MotorEnabled"] == st.motor_enabled
        assert st_msg.encode({**ref, "CRC": data[0]}) == data


def test_corrupted_frame_fails_its_crc(codec: ThrottleCodec) -> None:
    data = bytearray(codec.encode_command(Command(2, True, 3.0)))
    data[3] ^= 0x01
    _, ok = codec.decode_command(bytes(data))
    assert not ok
    # a command frame put on the status identifier fails (different data id)
    _, ok = codec.decode_status(codec.encode_command(Command(2, True, 3.0)))
    assert not ok


def test_wrong_length_is_refused(codec: ThrottleCodec) -> None:
    with pytest.raises(CodecError, match="8 data bytes"):
        codec.decode_status(bytes(7))


def test_decode_frame_names_signals_and_choices(codec: ThrottleCodec) -> None:
    frame = codec.decode_frame(0x100, codec.encode_command(Command(9, True, -2.5)))
    assert frame.name == "ThrottleCommand" and frame.crc_ok and frame.alive_counter == 9
    assert frame.signals["MotorVoltage"] == pytest.approx(-2.5)
    assert str(frame.signals["MotorEnable"]) == "on"
    with pytest.raises(CodecError, match="0x7FF"):
        codec.decode_frame(0x7FF, bytes(8))
