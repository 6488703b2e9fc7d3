"""CSV logs and TensorBoard event files, without a TensorBoard dependency.

The event file is TensorFlow's record format (length, masked CRC-32C, a
serialized ``Event`` protobuf with a scalar ``Summary``), written by hand for
the handful of fields scalars need; ``tensorboard --logdir runs`` reads it.
"""

from __future__ import annotations

import csv
import socket
import struct
import time
from pathlib import Path


def _crc32c_table() -> list[int]:
    table = []
    for i in range(256):
        crc = i
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
        table.append(crc)
    return table


_TABLE = _crc32c_table()


def crc32c(data: bytes) -> int:
    crc = 0xFFFFFFFF
    for byte in data:
        crc = _TABLE[(crc ^ byte) & 0xFF] ^ (crc >> 8)
    return crc ^ 0xFFFFFFFF


def _masked_crc(data: bytes) -> int:
    crc = crc32c(data)
    return (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        bits = value & 0x7F
        value >>= 7
        if value:
            out.append(bits | 0x80)
        else:
            out.append(bits)
            return bytes(out)


def _field(number: int, wire_type: int, payload: bytes) -> bytes:
    return _varint((number << 3) | wire_type) + payload


def _length_delimited(number: int, payload: bytes) -> bytes:
    return _field(number, 2, _varint(len(payload)) + payload)


def encode_scalar_event(tag: str, value: float, step: int, wall_time: float) -> bytes:
    summary_value = _length_delimited(1, tag.encode()) + _field(2, 5, struct.pack("<f", value))
    summary = _length_delimited(1, summary_value)
    return _field(1, 1, struct.pack("<d", wall_time)) + _field(2, 0, _varint(step)) + _length_delimited(5, summary)


def encode_record(data: bytes) -> bytes:
    header = struct.pack("<Q", len(data))
    return header + struct.pack("<I", _masked_crc(header)) + data + struct.pack("<I", _masked_crc(data))


def read_records(path: str | Path) -> list[bytes]:
    """The records of an event file, checking both CRCs (for tests)."""
    blob = Path(path).read_bytes()
    records, offset = [], 0
    while offset < len(blob):
        header = blob[offset:offset + 8]
        (length,) = struct.unpack("<Q", header)
        (header_crc,) = struct.unpack("<I", blob[offset + 8:offset + 12])
        data = blob[offset + 12:offset + 12 + length]
        (data_crc,) = struct.unpack("<I", blob[offset + 12 + length:offset + 16 + length])
        if header_crc != _masked_crc(header) or data_crc != _masked_crc(data):
            raise ValueError(f"corrupt record at byte {offset} of {path}")
        records.append(data)
        offset += 16 + length
    return records


class TensorBoardWriter:
    def __init__(self, log_dir: str | Path) -> None:
        log_dir = Path(log_dir)
        log_dir.mkdir(parents=True, exist_ok=True)
        name = f"events.out.tfevents.{int(time.time())}.{socket.gethostname()}"
        self.path = log_dir / name
        self._file = open(self.path, "ab")
        version = _field(1, 1, struct.pack("<d", time.time())) + _length_delimited(3, b"brain.Event:2")
        self._file.write(encode_record(version))

    def scalars(self, values: dict[str, float], step: int) -> None:
        now = time.time()
        for tag, value in values.items():
            self._file.write(encode_record(encode_scalar_event(tag, float(value), step, now)))
        self._file.flush()

    def close(self) -> None:
        self._file.close()


class CsvLog:
    """Rows appended to a CSV file; new columns are appended to the header."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def write(self, row: dict) -> None:
        rows, fields = [], list(row)
        if self.path.exists():
            with open(self.path, newline="") as f:
                reader = csv.DictReader(f)
                rows = list(reader)
                fields = list(reader.fieldnames or []) + [k for k in row if k not in (reader.fieldnames or [])]
        if rows and fields != list(rows[0].keys()):
            with open(self.path, "w", newline="") as f:
                writer = csv.DictWriter(f, fields)
                writer.writeheader()
                writer.writerows(rows)
        new = not self.path.exists()
        with open(self.path, "a", newline="") as f:
            writer = csv.DictWriter(f, fields)
            if new:
                writer.writeheader()
            writer.writerow(row)
