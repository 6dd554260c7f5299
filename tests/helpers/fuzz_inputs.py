"""Broken inputs shared by the reader fuzz tests (tests/test_fuzz_readers.py) and the CLI
fuzz (scripts/cli_fuzz.py): TOML written from plain values, including the ones no TOML
library writes (inf, nan, mixed arrays), and a PNG whose header lies about its size."""

from __future__ import annotations

import io
import json
import math
import struct
import zlib

import numpy as np


def toml_value(v) -> str:
    """A TOML value for ``v``; floats written as TOML spells them (``inf``, ``nan``), the
    strings ``"inf"``/``"nan"`` too, so a caller can ask for them without a float."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v in ("inf", "nan", "-inf"):
        return v
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_text(tables: dict) -> str:
    """TOML of a dict whose top level holds plain keys and tables (inline below that)."""
    top = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in tables.items() if not isinstance(v, dict)]
    parts = ["\n".join(top)]
    for k, v in tables.items():
        if isinstance(v, dict):
            parts.append(f"[{json.dumps(k)}]\n" + "\n".join(f"{json.dumps(a)} = {toml_value(b)}" for a, b in v.items()))
    return "\n".join(parts) + "\n"


def png_claiming(width: int, height: int) -> bytes:
    """A 4 x 4 greyscale PNG whose header claims ``width`` x ``height`` (CRC fixed up): a
    tiny file that would decode to gigabytes."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.full((4, 4), 254, np.uint8)).save(buf, format="PNG")
    data = bytearray(buf.getvalue())
    i = data.index(b"IHDR")
    data[i + 4:i + 12] = struct.pack(">II", width, height)
    data[i + 17:i + 21] = struct.pack(">I", zlib.crc32(bytes(data[i:i + 17])))
    return bytes(data)
