"""CRC-8 SAE J1850 against AUTOSAR's published values and the frame protection scheme."""

import pytest

from hardware.can.crc import crc8_sae_j1850, frame_crc


def test_check_value_of_123456789() -> None:
    # the catalogue check value of CRC-8/SAE-J1850 (AUTOSAR Crc_CalculateCRC8)
    assert crc8_sae_j1850(b"123456789") == 0x4B


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        # AUTOSAR SWS CRC Library, "8-bit SAE J1850 CRC Calculation" examples
        ("00000000", 0x59),
        ("F20183", 0x37),
        ("0FAA0055", 0x79),
        ("00FF5511", 0xB8),
        ("332255AABBCCDDEEFF", 0xCB),
        ("926B55", 0x8C),
        ("FFFFFFFF", 0x74),
    ],
)
def test_autosar_examples(data: str, expected: int) -> None:
    assert crc8_sae_j1850(bytes.fromhex(data)) == expected


def test_frame_crc_is_crc_over_data_id_then_bytes_1_to_7() -> None:
    frame = bytes.fromhex("00 13 40 1F 00 00 00 00")
    expected = crc8_sae_j1850(bytes([0x01, 0x1C]) + frame[1:])
    assert frame_crc(0x1C01, frame) == expected
    # byte 0 (the CRC slot) does not enter
    assert frame_crc(0x1C01, b"\xff" + frame[1:]) == expected


def test_frame_crc_depends_on_data_id_and_every_bit() -> None:
    frame = bytearray(8)
    base = frame_crc(0x1C01, frame)
    assert frame_crc(0x1C02, frame) != base
    for bit in range(8, 64):
        flipped = bytearray(frame)
        flipped[bit // 8] ^= 1 << (bit % 8)
        assert frame_crc(0x1C01, flipped) != base  # CRC-8 detects every 1-bit error


def test_frame_crc_refuses_a_wide_data_id() -> None:
    with pytest.raises(ValueError, match="data_id"):
        frame_crc(0x10000, bytes(8))
