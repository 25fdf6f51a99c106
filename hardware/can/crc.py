"""CRC-8 SAE J1850 (AUTOSAR ``Crc_CalculateCRC8``) and the bench bus's frame protection.

The CRC: polynomial 0x1D, initial value 0xFF, final XOR 0xFF, no reflection; its check
value (the CRC of the ASCII string ``"123456789"``) is 0x4B.

Frame protection (AUTOSAR E2E profile 1 style, data id mode "both"): byte 0 of every
bench frame is the CRC over ``[data_id & 0xFF, data_id >> 8, byte 1, ..., byte 7]``.
The 16-bit data id is a per-message constant (the DBC attribute ``E2E_DataID``) that is
not transmitted, so a frame that lands on the wrong identifier fails its CRC.
"""

from __future__ import annotations

from collections.abc import Iterable

POLY = 0x1D
INIT = 0xFF
XOR_OUT = 0xFF


def _table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ POLY) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_TABLE = _table()


def crc8_sae_j1850(data: Iterable[int], crc: int = INIT) -> int:
    """CRC-8 SAE J1850 of ``data`` (bytes or ints 0..255), starting from ``crc``."""
    for byte in data:
        crc = _TABLE[(crc ^ byte) & 0xFF]
    return crc ^ XOR_OUT


def frame_crc(data_id: int, payload: bytes | bytearray) -> int:
    """The protection CRC of a bench frame: over the data id (low byte first) and bytes 1..7.

    ``payload`` is the whole frame; its byte 0 (the CRC itself) is skipped.
    """
    if not 0 <= data_id <= 0xFFFF:
        raise ValueError(f"data_id must be a 16-bit value, got {data_id}")
    crc = INIT
    for byte in (data_id & 0xFF, data_id >> 8):
        crc = _TABLE[crc ^ byte]
    for byte in payload[1:]:
        crc = _TABLE[crc ^ byte]
    return crc ^ XOR_OUT
