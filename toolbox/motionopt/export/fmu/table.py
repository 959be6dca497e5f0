"""The FMU's embedded table (`resources/table.motab`), format "MOTIONTB" version 1.

Little-endian: 8-byte magic b"MOTIONTB", uint32 version = 1, uint32 rows R >= 1, uint32 columns
C >= 2 (time + signals), uint32 flags = 0, then R*C float64 row-major (time first in each row).
The file is exactly 24 + 8*R*C bytes. The C reader (export/src/mo_table.c) checks all of it, plus
finite values and strictly increasing time; `decode_table` here applies the same rules.
"""

from __future__ import annotations

import struct

import numpy as np

MAGIC = b"MOTIONTB"
VERSION = 1
HEADER = struct.Struct("<8sIIII")
TABLE_FILE = "table.motab"
# the plant section (simulate.params) an FMU carries, so `motionopt simulate` can rebuild the plant
# from the FMU alone: named here, in the FMU layout, because the export writes it first
PLANT_FILE = "plant.json"  # inside an FMU: resources/plant.json


def encode_table(data: np.ndarray) -> bytes:
    """(R, C) float64 (time in column 0) -> file bytes."""
    data = np.ascontiguousarray(data, dtype="<f8")
    if data.ndim != 2 or data.shape[0] < 1 or data.shape[1] < 2:
        raise ValueError(f"a table needs >= 1 row and >= 2 columns, got shape {data.shape}")
    rows, cols = data.shape
    return HEADER.pack(MAGIC, VERSION, rows, cols, 0) + data.tobytes()


def decode_table(blob: bytes, columns: int | None = None) -> np.ndarray:
    """File bytes -> (R, C) float64; ValueError with the reason if the file is malformed (or
    does not have `columns` columns, when given)."""
    if len(blob) < HEADER.size:
        raise ValueError(f"truncated: {len(blob)} bytes, header needs {HEADER.size}")
    magic, version, rows, cols, flags = HEADER.unpack_from(blob)
    if magic != MAGIC:
        raise ValueError("bad magic")
    if version != VERSION or flags != 0:
        raise ValueError(f"unsupported version {version} / flags {flags}")
    if rows < 1 or cols < 2 or (columns is not None and cols != columns):
        raise ValueError(f"bad shape {rows} x {cols}")
    if len(blob) != HEADER.size + 8 * rows * cols:
        raise ValueError(f"{len(blob)} bytes for {rows} x {cols} values")
    data = np.frombuffer(blob, dtype="<f8", offset=HEADER.size).reshape(rows, cols).astype(float)
    if not np.all(np.isfinite(data)):
        raise ValueError("non-finite value")
    if rows > 1 and not np.all(np.diff(data[:, 0]) > 0):
        raise ValueError("time not strictly increasing")
    return data
