"""Map files: ROS map_server (YAML + PGM/PNG) and MovingAI ``.map``.

    grid = load_map("maps/warehouse.yaml")       # dispatches on the extension
    save_ros_map(grid, "out/copy.yaml")          # writes out/copy.yaml + out/copy.pgm
    save_movingai(grid, "out/copy.map")
    data = ros_map_zip_bytes(grid, "copy")       # copy.yaml + copy.pgm in a zip, for downloads

ROS map_server format (http://wiki.ros.org/map_server). The YAML holds ``image`` (path,
relative to the YAML file unless absolute), ``resolution`` (m/pixel), ``origin``
[x, y, yaw] (pose of the lower-left pixel), ``negate`` (0/1), ``occupied_thresh``,
``free_thresh`` and optionally ``mode`` (trinary, the default; scale; raw). A pixel of
value x (channels averaged, scaled to 0..255) has occupancy probability
p = (255 - x)/255, or x/255 when negated. p > occupied_thresh is occupied,
p < free_thresh is free, anything in between is unknown; a transparent pixel of a PNG
with alpha is unknown too. In raw mode x itself is the occupancy in percent (0..100,
above 100 unknown) and is compared with the same thresholds.

Unknown cells are treated as occupied. The planner must not route the robot through
space nobody has seen: an unknown cell may hold a wall, and a plan through it would be
reported collision-free when it is not (Nav2's planners do the same by default,
``allow_unknown: false``-style). It also keeps the success metric honest.

A yaw in the origin is ignored with a warning, as most of ROS does: the grid is axis-aligned.

MovingAI format (https://movingai.com/benchmarks/formats.html): four header lines
``type octile`` / ``height H`` / ``width W`` / ``map`` and then H rows of W characters.
'@', 'O', 'T' and 'W' are blocked, '.', 'G' and 'S' free. The files carry no scale, so a
cell is read as ``resolution_m`` (default 0.1 m, the paper's resolution) with the origin
at (0, 0). The first row is the top of the map (largest y), as in an image.

Every bad input raises InputError with a one-line message naming the file and the field.
"""

from __future__ import annotations

import io
import json
import math
import re
import sys
import zipfile
from pathlib import Path

import numpy as np
import yaml

from workbench.core.maps.grid import OccupancyGrid
from workbench.errors import InputError
from workbench.fileio import atomic_path, read_input_bytes

ROS_EXTENSIONS = (".yaml", ".yml")
MOVINGAI_EXTENSIONS = (".map",)

# What map_saver writes: black occupied, near-white free, ROS1 thresholds.
OCCUPIED_PIXEL = 0
FREE_PIXEL = 254
DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.196

MOVINGAI_BLOCKED = "@OTW"
MOVINGAI_FREE = ".GS"
MOVINGAI_DEFAULT_RESOLUTION_M = 0.1

ROS_MODES = ("trinary", "scale", "raw")


# --- dispatch ------------------------------------------------------------------------


def load_map(path: str | Path, resolution_m: float = MOVINGAI_DEFAULT_RESOLUTION_M) -> OccupancyGrid:
    """Read a map file: ``.yaml``/``.yml`` (ROS map_server) or ``.map`` (MovingAI).

    ``resolution_m`` is only used for MovingAI files, which carry no scale.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext in ROS_EXTENSIONS:
        return load_ros_map(path)
    if ext in MOVINGAI_EXTENSIONS:
        return load_movingai(path, resolution_m=resolution_m)
    raise InputError(f"{path}: unknown map format '{path.suffix}' (expected .yaml, .yml or .map)")


def save_map(grid: OccupancyGrid, path: str | Path, endpoints: dict | None = None) -> list[Path]:
    """Write ``grid`` in the format given by the extension; returns the files written.
    ``endpoints`` (start/goal) go into a ROS YAML; MovingAI files have no place for them."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext in ROS_EXTENSIONS:
        return save_ros_map(grid, path, endpoints=endpoints)
    if ext in MOVINGAI_EXTENSIONS:
        save_movingai(grid, path)
        return [path]
    raise InputError(f"{path}: unknown map format '{path.suffix}' (expected .yaml, .yml or .map)")


# --- ROS map_server: reading ---------------------------------------------------------


def _read_yaml(path: Path) -> dict:
    try:
        text = read_input_bytes(path, "map file").decode()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text YAML file") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError(f"{path}: not valid YAML{where}: {problem}") from None
    if data is None:
        raise InputError(f"{path}: empty map file")
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a YAML mapping with image, resolution, origin, ..., got {type(data).__name__}")
    return data


def _as_number(value) -> float | None:
    """A YAML scalar as a float, or None. PyYAML follows YAML 1.1, where ``1e-05`` (no
    dot) is a string; yaml-cpp, which ROS uses, reads it as a number, so we do too."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    return None


def _number(path: Path, data: dict, key: str) -> float:
    if key not in data:
        raise InputError(f"{path}: missing field '{key}'")
    value = _as_number(data[key])
    if value is None:
        raise InputError(f"{path}: field '{key}' must be a number, got {data[key]!r}")
    if not math.isfinite(value):
        raise InputError(f"{path}: field '{key}' must be finite, got {value}")
    return value


def _ros_metadata(path: Path, data: dict) -> dict:
    """Validated fields of a map_server YAML."""
    image = data.get("image")
    if "image" not in data:
        raise InputError(f"{path}: missing field 'image'")
    if not isinstance(image, str) or not image.strip():
        raise InputError(f"{path}: field 'image' must be a file name, got {image!r}")
    resolution = _number(path, data, "resolution")
    if resolution <= 0:
        raise InputError(f"{path}: field 'resolution' must be positive, got {resolution:g}")
    if "origin" not in data:
        raise InputError(f"{path}: missing field 'origin'")
    origin = data["origin"]
    values = [_as_number(v) for v in origin] if isinstance(origin, (list, tuple)) else []
    if len(values) not in (2, 3) or any(v is None for v in values):
        raise InputError(f"{path}: field 'origin' must be [x, y, yaw] numbers, got {origin!r}")
    origin = values
    if not all(math.isfinite(v) for v in origin):
        raise InputError(f"{path}: field 'origin' must be finite, got {origin}")
    if len(origin) == 3 and abs(origin[2]) > 1e-9:
        print(f"warning: {path}: origin yaw {origin[2]:g} rad ignored (the grid is axis-aligned)", file=sys.stderr)
    occ = _number(path, data, "occupied_thresh")
    free = _number(path, data, "free_thresh")
    for key, value in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            raise InputError(f"{path}: field '{key}' must be in [0, 1], got {value:g}")
    if free > occ:
        raise InputError(f"{path}: field 'free_thresh' ({free:g}) must not exceed 'occupied_thresh' ({occ:g})")
    if "negate" not in data:
        raise InputError(f"{path}: missing field 'negate'")
    negate = data["negate"]
    if negate not in (0, 1) or isinstance(negate, float):  # True/False are 1/0 too
        raise InputError(f"{path}: field 'negate' must be 0 or 1, got {negate!r}")
    mode = data.get("mode", "trinary")
    if not isinstance(mode, str) or mode.lower() not in ROS_MODES:
        raise InputError(f"{path}: field 'mode' must be one of {', '.join(ROS_MODES)}, got {mode!r}")
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    return {
        "image": image_path,
        "resolution": resolution,
        "origin": (origin[0], origin[1]),
        "occupied_thresh": occ,
        "free_thresh": free,
        "negate": bool(negate),
        "mode": mode.lower(),
    }


def _pgm_tokens(data: bytes, path: Path, count: int) -> tuple[list[bytes], int]:
    """The first ``count`` header tokens of a PNM file (comments skipped) and where they end."""
    tokens: list[bytes] = []
    i, n = 0, len(data)
    while len(tokens) < count:
        while i < n and data[i : i + 1].isspace():
            i += 1
        if i < n and data[i : i + 1] == b"#":
            while i < n and data[i : i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        if i >= n:
            raise InputError(f"{path}: truncated PGM header")
        j = i
        while j < n and not data[j : j + 1].isspace() and data[j : j + 1] != b"#":
            j += 1
        tokens.append(data[i:j])
        i = j
    return tokens, i


def read_pgm(path: Path) -> np.ndarray:
    """A PGM image (binary P5 or plain P2, 8 or 16 bit) as float values in 0..255, top row first."""
    data = read_input_bytes(path, "map image")
    if data[:2] not in (b"P5", b"P2"):
        raise InputError(f"{path}: not a PGM image (expected magic P5 or P2, got {data[:2]!r})")
    tokens, end = _pgm_tokens(data, path, 4)
    try:
        width, height, maxval = int(tokens[1]), int(tokens[2]), int(tokens[3])
    except ValueError:
        raise InputError(f"{path}: corrupt PGM header {b' '.join(tokens).decode(errors='replace')!r}") from None
    if width <= 0 or height <= 0:
        raise InputError(f"{path}: PGM size must be positive, got {width} x {height}")
    if not 0 < maxval < 65536:
        raise InputError(f"{path}: PGM maxval must be in 1..65535, got {maxval}")
    count = width * height
    if tokens[0] == b"P5":
        body = data[end + 1 :]  # exactly one whitespace byte ends the header
        depth = 2 if maxval > 255 else 1
        if len(body) < count * depth:
            raise InputError(f"{path}: truncated PGM data: {len(body)} bytes for {width} x {height} pixels")
        raw = np.frombuffer(body[: count * depth], dtype=">u2" if depth == 2 else np.uint8)
    else:
        fields = data[end:].split()
        if len(fields) < count:
            raise InputError(f"{path}: truncated PGM data: {len(fields)} values for {width} x {height} pixels")
        try:
            raw = np.array(fields[:count], dtype=np.int64)
        except ValueError:
            raise InputError(f"{path}: corrupt PGM data (non-numeric pixel value)") from None
    if raw.max(initial=0) > maxval:
        raise InputError(f"{path}: PGM pixel value {int(raw.max())} exceeds maxval {maxval}")
    return raw.reshape(height, width).astype(float) * (255.0 / maxval)


def read_image(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """(value 0..255 with channels averaged, alpha 0..255 or None), top row first."""
    if path.suffix.lower() == ".pgm":
        return read_pgm(path), None
    if not path.exists():
        raise InputError(f"map image not found: {path}")
    try:
        from PIL import Image

        with Image.open(path) as img:
            img.load()
            has_alpha = img.mode in ("RGBA", "LA", "PA") or (img.mode == "P" and "transparency" in img.info)
            if img.mode in ("I;16", "I;16B", "I;16L", "I"):
                # 16-bit greyscale: scale to 0..255 like a PGM with maxval 65535.
                arr = np.asarray(img, dtype=float)
                top = 255.0 if img.mode == "I" and arr.max(initial=0) <= 255 else 65535.0
                return arr * (255.0 / top), None
            rgba = np.asarray(img.convert("RGBA" if has_alpha else "RGB"), dtype=float)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001  # Pillow raises many types for corrupt or truncated files
        raise InputError(f"{path}: cannot read map image: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    value = rgba[..., :3].mean(axis=-1)
    return value, (rgba[..., 3] if has_alpha else None)


def classify_pixels(value: np.ndarray, alpha: np.ndarray | None, meta: dict) -> tuple[np.ndarray, np.ndarray]:
    """(occupied, unknown) boolean masks of an image under the YAML's mode and thresholds."""
    occ_t, free_t = meta["occupied_thresh"], meta["free_thresh"]
    if meta["mode"] == "raw":
        p = value / 100.0  # the pixel is the occupancy in percent
        beyond = value > 100.0
    else:
        p = value / 255.0 if meta["negate"] else (255.0 - value) / 255.0
        beyond = np.zeros(value.shape, bool)
    occupied = (p > occ_t) & ~beyond
    free = (p < free_t) & ~beyond
    unknown = ~occupied & ~free
    if alpha is not None and meta["mode"] != "raw":
        unknown |= alpha < 255.0
        occupied &= alpha >= 255.0
    return occupied, unknown


def load_ros_map_layers(path: str | Path) -> tuple[OccupancyGrid, np.ndarray]:
    """The map with unknown cells blocked, and the unknown mask (row 0 = smallest y)."""
    path = Path(path)
    meta = _ros_metadata(path, _read_yaml(path))
    value, alpha = read_image(meta["image"])
    occupied, unknown = classify_pixels(value, alpha, meta)
    # Images store the top row first; the grid's row 0 is the smallest y.
    occupied, unknown = np.flipud(occupied), np.flipud(unknown)
    grid = OccupancyGrid(occupied | unknown, meta["resolution"], meta["origin"])
    return grid, unknown


def load_ros_map(path: str | Path) -> OccupancyGrid:
    """A ROS map_server map (YAML + PGM/PNG); unknown cells count as occupied."""
    return load_ros_map_layers(path)[0]


ENDPOINT_KEYS = ("start", "goal")


def read_ros_endpoints(path: str | Path) -> dict[str, tuple[float, float]]:
    """The optional ``start: [x, y]`` / ``goal: [x, y]`` (world metres) of a map YAML.

    map_server and Nav2 ignore keys they do not know, so a map can carry the task it was
    made for; a key that is present but malformed is an InputError naming it.
    """
    path = Path(path)
    if path.suffix.lower() not in ROS_EXTENSIONS:
        return {}
    data = _read_yaml(path)
    out = {}
    for key in ENDPOINT_KEYS:
        if key not in data:
            continue
        value = data[key]
        xy = [_as_number(v) for v in value] if isinstance(value, (list, tuple)) else []
        if len(xy) != 2 or any(v is None or not math.isfinite(v) for v in xy):
            raise InputError(f"{path}: field '{key}' must be [x, y] finite numbers in metres, got {value!r}")
        out[key] = (xy[0], xy[1])
    return out


# --- ROS map_server: writing ---------------------------------------------------------


def encode_pgm(grid: OccupancyGrid) -> bytes:
    """Binary P5 PGM of the grid as map_saver writes it: 0 occupied, 254 free, top row first."""
    pixels = np.where(np.flipud(grid.occupied), OCCUPIED_PIXEL, FREE_PIXEL).astype(np.uint8)
    header = f"P5\n# workbench occupancy grid, {grid.resolution_m:g} m/pixel\n{grid.width} {grid.height}\n255\n"
    return header.encode("ascii") + pixels.tobytes()


def encode_png(grid: OccupancyGrid) -> bytes:
    from PIL import Image

    pixels = np.where(np.flipud(grid.occupied), OCCUPIED_PIXEL, FREE_PIXEL).astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(pixels, mode="L").save(buf, format="PNG")
    return buf.getvalue()


def _yaml_float(v: float) -> str:
    """Shortest round-tripping form that every YAML reader takes as a float ('1.0e-05')."""
    text = repr(float(v))
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def ros_yaml_text(grid: OccupancyGrid, image_name: str, endpoints: dict | None = None) -> str:
    """The map_server YAML; ``endpoints`` ({"start": (x, y), "goal": (x, y)}) adds the
    optional start/goal keys that :func:`read_ros_endpoints` reads back."""
    ox, oy = grid.origin_xy
    # A JSON string is a valid YAML double-quoted scalar: safe for any file name.
    image = image_name if re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9._-]*", image_name) else json.dumps(image_name)
    return (
        f"image: {image}\n"
        "mode: trinary\n"
        f"resolution: {_yaml_float(grid.resolution_m)}\n"
        f"origin: [{_yaml_float(ox)}, {_yaml_float(oy)}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {DEFAULT_OCCUPIED_THRESH}\n"
        f"free_thresh: {DEFAULT_FREE_THRESH}\n"
    ) + "".join(f"{key}: [{_yaml_float(xy[0])}, {_yaml_float(xy[1])}]\n" for key, xy in (endpoints or {}).items())


def save_ros_map(grid: OccupancyGrid, yaml_path: str | Path, image_format: str = "pgm",
                 endpoints: dict | None = None) -> list[Path]:
    """Write ``NAME.yaml`` and ``NAME.pgm`` (or ``.png``) beside it; returns both paths.

    Both files are encoded in memory first and written to temporary files; the image is
    moved into place before the YAML that names it, so a failure leaves no half-written
    pair (and an existing pair untouched).
    """
    yaml_path = Path(yaml_path)
    if yaml_path.suffix.lower() not in ROS_EXTENSIONS:
        raise InputError(f"{yaml_path}: a ROS map must be saved as .yaml or .yml")
    fmt = image_format.lower().lstrip(".")
    if fmt not in ("pgm", "png"):
        raise InputError(f"image format must be pgm or png, got {image_format!r}")
    image_path = yaml_path.with_suffix("." + fmt)
    image_bytes = encode_pgm(grid) if fmt == "pgm" else encode_png(grid)
    yaml_bytes = ros_yaml_text(grid, image_path.name, endpoints).encode()
    with atomic_path(yaml_path) as yaml_tmp, atomic_path(image_path) as image_tmp:
        image_tmp.write_bytes(image_bytes)
        yaml_tmp.write_bytes(yaml_bytes)
    return [yaml_path, image_path]


_SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,100}$")


def ros_map_zip_bytes(grid: OccupancyGrid, name: str, endpoints: dict | None = None) -> bytes:
    """``NAME.yaml`` + ``NAME.pgm`` in a zip archive, for the browser's export button
    (``endpoints`` as in :func:`ros_yaml_text`)."""
    if not isinstance(name, str) or not _SAFE_NAME.match(name) or name.endswith((".yaml", ".yml")):
        raise InputError(f"map name must be letters, digits, '.', '_' or '-' without extension, got {name!r}")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        # A fixed timestamp keeps the archive byte-identical for the same map.
        for member, data in ((f"{name}.yaml", ros_yaml_text(grid, f"{name}.pgm", endpoints).encode()),
                             (f"{name}.pgm", encode_pgm(grid))):
            zf.writestr(zipfile.ZipInfo(member, date_time=(2000, 1, 1, 0, 0, 0)), data, compress_type=zipfile.ZIP_DEFLATED)
    return buf.getvalue()


# --- MovingAI ------------------------------------------------------------------------


def parse_movingai(text: str, source: str = "map", resolution_m: float = MOVINGAI_DEFAULT_RESOLUTION_M) -> OccupancyGrid:
    """An OccupancyGrid from the text of a MovingAI ``.map`` file."""
    if not math.isfinite(resolution_m) or resolution_m <= 0:
        raise InputError(f"resolution must be positive, got {resolution_m}")
    lines = text.splitlines()
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip().lower() != "map":
        parts = lines[i].split()
        if len(parts) == 2 and parts[0].lower() in ("type", "height", "width"):
            header[parts[0].lower()] = parts[1]
        elif parts:
            raise InputError(f"{source}: line {i + 1}: unexpected header line {lines[i].strip()[:40]!r}")
        i += 1
    if i == len(lines):
        raise InputError(f"{source}: missing 'map' line (not a MovingAI map file)")
    for key in ("type", "height", "width"):
        if key not in header:
            raise InputError(f"{source}: missing header field '{key}'")
    size = {}
    for key in ("height", "width"):
        try:
            size[key] = int(header[key])
        except ValueError:
            raise InputError(f"{source}: header field '{key}' must be an integer, got {header[key]!r}") from None
        if size[key] <= 0:
            raise InputError(f"{source}: header field '{key}' must be positive, got {size[key]}")
    h, w = size["height"], size["width"]
    rows = [ln.rstrip() for ln in lines[i + 1 :]]
    while rows and not rows[-1]:
        rows.pop()
    if len(rows) != h:
        what = "truncated" if len(rows) < h else "size mismatch"
        raise InputError(f"{source}: {what}: header says height {h}, found {len(rows)} rows")
    bad_len = next((k for k, r in enumerate(rows) if len(r) != w), None)
    if bad_len is not None:
        raise InputError(
            f"{source}: size mismatch: row {bad_len + 1} has {len(rows[bad_len])} characters, header says width {w}"
        )
    chars = np.frombuffer("".join(rows).encode("latin-1", errors="replace"), dtype="S1").reshape(h, w)
    blocked = np.isin(chars, np.frombuffer(MOVINGAI_BLOCKED.encode(), dtype="S1"))
    free = np.isin(chars, np.frombuffer(MOVINGAI_FREE.encode(), dtype="S1"))
    other = ~(blocked | free)
    if other.any():
        r, c = np.argwhere(other)[0]
        raise InputError(f"{source}: row {r + 1}, column {c + 1}: unknown terrain character {rows[r][c]!r}")
    # First row is the top of the map; the grid's row 0 is the smallest y.
    return OccupancyGrid(np.flipud(blocked), resolution_m, (0.0, 0.0))


def load_movingai(path: str | Path, resolution_m: float = MOVINGAI_DEFAULT_RESOLUTION_M) -> OccupancyGrid:
    """A MovingAI ``.map`` file; each cell is ``resolution_m`` metres."""
    path = Path(path)
    text = read_input_bytes(path, "map file").decode("latin-1")
    return parse_movingai(text, source=str(path), resolution_m=resolution_m)


def movingai_text(grid: OccupancyGrid) -> str:
    # One byte per cell plus a newline column, built as an array (no per-cell Python).
    chars = np.full((grid.height, grid.width + 1), ord("\n"), dtype=np.uint8)
    chars[:, :-1] = np.where(np.flipud(grid.occupied), ord("@"), ord("."))
    return f"type octile\nheight {grid.height}\nwidth {grid.width}\nmap\n" + chars.tobytes().decode("ascii")


def save_movingai(grid: OccupancyGrid, path: str | Path) -> None:
    """Write a MovingAI ``.map`` ('@' blocked, '.' free); resolution and origin are not stored."""
    path = Path(path)
    if path.suffix.lower() not in MOVINGAI_EXTENSIONS:
        raise InputError(f"{path}: a MovingAI map must be saved as .map")
    with atomic_path(path) as tmp:
        tmp.write_text(movingai_text(grid))
