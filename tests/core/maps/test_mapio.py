import io
import zipfile

import numpy as np
import pytest
from PIL import Image

from workbench.core.maps import mapio
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapio import (
    load_map,
    load_movingai,
    load_ros_map,
    load_ros_map_layers,
    ros_map_zip_bytes,
    save_map,
    save_movingai,
    save_ros_map,
)
from workbench.errors import InputError


def _grid(seed=0, shape=(23, 37), res=0.05, origin=(-1.5, 2.25)):
    rng = np.random.default_rng(seed)
    return OccupancyGrid(rng.random(shape) < 0.3, res, origin)


def _yaml(tmp_path, image="m.pgm", **over):
    fields = {
        "image": image,
        "resolution": 0.1,
        "origin": "[0.0, 0.0, 0.0]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    fields.update(over)
    text = "".join(f"{k}: {v}\n" for k, v in fields.items() if v is not None)
    p = tmp_path / "m.yaml"
    p.write_text(text)
    return p


def _write_pgm_p2(path, pixels, maxval=255):
    h, w = pixels.shape
    body = "\n".join(" ".join(str(int(v)) for v in row) for row in pixels)
    path.write_text(f"P2\n# a comment\n{w} {h}\n{maxval}\n{body}\n")


# --- round trips -------------------------------------------------------------------


def test_ros_pgm_round_trip(tmp_path):
    g = _grid()
    written = save_ros_map(g, tmp_path / "sub" / "map.yaml")
    assert [p.name for p in written] == ["map.yaml", "map.pgm"]
    h = load_map(tmp_path / "sub" / "map.yaml")
    assert np.array_equal(h.occupied, g.occupied)
    assert h.resolution_m == g.resolution_m and h.origin_xy == g.origin_xy
    # Only the pair is left behind, no temporary files.
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["map.pgm", "map.yaml"]


def test_ros_png_round_trip(tmp_path):
    g = _grid(1)
    save_ros_map(g, tmp_path / "map.yaml", image_format="png")
    assert "image: map.png" in (tmp_path / "map.yaml").read_text()
    h = load_ros_map(tmp_path / "map.yaml")
    assert np.array_equal(h.occupied, g.occupied)


def test_row_zero_is_smallest_y(tmp_path):
    # A single occupied cell in the image's top-left corner is the grid's top row.
    px = np.full((4, 5), 254, np.uint8)
    px[0, 0] = 0
    Image.fromarray(px).save(tmp_path / "m.png")
    g = load_ros_map(_yaml(tmp_path, image="m.png"))
    assert g.occupied[3, 0] and g.occupied.sum() == 1
    assert g.is_occupied([(0.05, 0.35)])[0]


def test_plain_p2_and_16_bit_pgm(tmp_path):
    px = np.array([[0, 65535, 40000], [65535, 0, 65535]])
    _write_pgm_p2(tmp_path / "m.pgm", px, maxval=65535)
    g = load_ros_map(_yaml(tmp_path))
    # 40000/65535 -> p = 0.39: between the thresholds -> unknown -> occupied.
    assert g.occupied[::-1].tolist() == [[True, False, True], [False, True, False]]
    data = b"P5\n3 1\n65535\n" + np.array([0, 65535, 0], ">u2").tobytes()
    (tmp_path / "m.pgm").write_bytes(data)
    assert load_ros_map(_yaml(tmp_path)).occupied.tolist() == [[True, False, True]]


def test_thresholds_and_unknown(tmp_path):
    # p = (255 - x)/255: x=0 -> 1.0 occupied, x=254 -> free, x=205 -> p=0.196 -> not < free -> unknown.
    px = np.array([[0, 254, 205, 200, 100, 89]], np.uint8)
    Image.fromarray(px).save(tmp_path / "m.png")
    grid, unknown = load_ros_map_layers(_yaml(tmp_path, image="m.png"))
    # 200 -> p=0.216 unknown, 100 -> p=0.61 unknown, 89 -> p=0.651 occupied.
    assert unknown[0].tolist() == [False, False, True, True, True, False]
    assert grid.occupied[0].tolist() == [True, False, True, True, True, True]
    # Wider free threshold: 200 and 205 become free.
    grid2 = load_ros_map(_yaml(tmp_path, image="m.png", free_thresh=0.3))
    assert grid2.occupied[0].tolist() == [True, False, False, False, True, True]


def test_negate_swaps_black_and_white(tmp_path):
    px = np.array([[0, 255]], np.uint8)
    Image.fromarray(px).save(tmp_path / "m.png")
    assert load_ros_map(_yaml(tmp_path, image="m.png")).occupied.tolist() == [[True, False]]
    assert load_ros_map(_yaml(tmp_path, image="m.png", negate=1)).occupied.tolist() == [[False, True]]


def test_colour_channels_are_averaged_and_alpha_is_unknown(tmp_path):
    rgba = np.zeros((1, 3, 4), np.uint8)
    rgba[0, 0] = (255, 255, 255, 255)  # white, opaque: free
    rgba[0, 1] = (255, 255, 255, 0)  # transparent: unknown
    rgba[0, 2] = (255, 0, 0, 255)  # average 85 -> p = 0.667 -> occupied
    Image.fromarray(rgba, mode="RGBA").save(tmp_path / "m.png")
    grid, unknown = load_ros_map_layers(_yaml(tmp_path, image="m.png", mode="scale"))
    assert grid.occupied[0].tolist() == [False, True, True]
    assert unknown[0].tolist() == [False, True, False]


def test_raw_mode_is_percent(tmp_path):
    px = np.array([[0, 10, 50, 90, 100, 255]], np.uint8)
    Image.fromarray(px).save(tmp_path / "m.png")
    grid, unknown = load_ros_map_layers(_yaml(tmp_path, image="m.png", mode="raw"))
    assert grid.occupied[0].tolist() == [False, False, True, True, True, True]
    assert unknown[0].tolist() == [False, False, True, False, False, True]


def test_absolute_image_path(tmp_path):
    g = _grid(2)
    save_ros_map(g, tmp_path / "a.yaml")
    other = tmp_path / "elsewhere"
    other.mkdir()
    p = _yaml(other, image=str(tmp_path / "a.pgm"))
    assert np.array_equal(load_ros_map(p).occupied, g.occupied)


def test_movingai_round_trip_and_terrain(tmp_path):
    g = _grid(3, res=0.1, origin=(0.0, 0.0))
    save_movingai(g, tmp_path / "m.map")
    h = load_map(tmp_path / "m.map")
    assert np.array_equal(h.occupied, g.occupied)
    (tmp_path / "t.map").write_text("type octile\nheight 2\nwidth 7\nmap\n@OTW.GS\n.......\n")
    t = load_movingai(tmp_path / "t.map", resolution_m=0.5)
    assert t.resolution_m == 0.5
    assert t.occupied[1].tolist() == [True, True, True, True, False, False, False]  # first line = top
    assert not t.occupied[0].any()


def test_save_map_dispatch_and_zip(tmp_path):
    g = _grid(4)
    assert save_map(g, tmp_path / "x.map") == [tmp_path / "x.map"]
    save_map(g, tmp_path / "x.yml")
    assert (tmp_path / "x.pgm").exists()
    data = ros_map_zip_bytes(g, "x")
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        assert sorted(zf.namelist()) == ["x.pgm", "x.yaml"]
        assert zf.read("x.pgm") == (tmp_path / "x.pgm").read_bytes()
        assert zf.read("x.yaml") == (tmp_path / "x.yml").read_bytes()


# --- bad input ---------------------------------------------------------------------


def _pgm(tmp_path):
    save_ros_map(_grid(), tmp_path / "good.yaml")
    (tmp_path / "m.pgm").write_bytes((tmp_path / "good.pgm").read_bytes())


YAML_CASES = [
    (dict(image=None), "missing field 'image'"),
    (dict(resolution=None), "missing field 'resolution'"),
    (dict(origin=None), "missing field 'origin'"),
    (dict(negate=None), "missing field 'negate'"),
    (dict(occupied_thresh=None), "missing field 'occupied_thresh'"),
    (dict(free_thresh=None), "missing field 'free_thresh'"),
    (dict(resolution=0), "'resolution' must be positive"),
    (dict(resolution=-0.1), "'resolution' must be positive"),
    (dict(resolution=".nan"), "'resolution' must be finite"),
    (dict(resolution="fine"), "'resolution' must be a number"),
    (dict(origin="[0, .nan, 0]"), "'origin' must be finite"),
    (dict(origin="[0]"), "'origin' must be [x, y, yaw]"),
    (dict(origin="zero"), "'origin' must be [x, y, yaw]"),
    (dict(occupied_thresh=1.5), "'occupied_thresh' must be in [0, 1]"),
    (dict(free_thresh=".nan"), "'free_thresh' must be finite"),
    (dict(free_thresh=0.9), "'free_thresh' (0.9) must not exceed"),
    (dict(negate=2), "'negate' must be 0 or 1"),
    (dict(mode="fancy"), "'mode' must be one of"),
    (dict(image="[1, 2]"), "'image' must be a file name"),
    (dict(image="nothere.pgm"), "map image not found"),
]


@pytest.mark.parametrize("over, words", YAML_CASES)
def test_bad_yaml_fields(tmp_path, over, words):
    _pgm(tmp_path)
    p = _yaml(tmp_path, **over)
    with pytest.raises(InputError) as info:
        load_map(p)
    msg = str(info.value)
    assert words in msg and "\n" not in msg
    assert str(tmp_path) in msg


@pytest.mark.parametrize(
    "content, words",
    [
        (None, "map file not found"),
        ("", "empty map file"),
        ("image: [unclosed\n", "not valid YAML"),
        ("- a\n- b\n", "expected a YAML mapping"),
    ],
)
def test_bad_yaml_files(tmp_path, content, words):
    p = tmp_path / "m.yaml"
    if content is not None:
        p.write_text(content)
    with pytest.raises(InputError, match=words):
        load_map(p)


@pytest.mark.parametrize(
    "data, words",
    [
        (b"P5\n10 10\n255\n" + bytes(50), "truncated PGM data"),
        (b"P5\n10 10", "truncated PGM header"),
        (b"P5\nten 10\n255\n" + bytes(100), "corrupt PGM header"),
        (b"P5\n0 10\n255\n", "size must be positive"),
        (b"P5\n2 1\n0\n\x00\x00", "maxval"),
        (b"P2\n2 2\n255\n0 0 0\n", "truncated PGM data"),
        (b"P2\n2 1\n255\n0 x\n", "non-numeric"),
        (b"P2\n2 1\n100\n0 200\n", "exceeds maxval"),
        (b"GIF89a....", "not a PGM image"),
    ],
)
def test_bad_pgm(tmp_path, data, words):
    (tmp_path / "m.pgm").write_bytes(data)
    with pytest.raises(InputError) as info:
        load_map(_yaml(tmp_path))
    assert words in str(info.value) and "m.pgm" in str(info.value)


def test_corrupt_and_truncated_png(tmp_path):
    buf = io.BytesIO()
    noise = (np.random.default_rng(0).random((40, 40)) * 255).astype(np.uint8)  # does not compress away
    Image.fromarray(noise).save(buf, format="PNG")
    (tmp_path / "m.png").write_bytes(buf.getvalue()[: len(buf.getvalue()) // 2])
    with pytest.raises(InputError, match="cannot read map image"):
        load_map(_yaml(tmp_path, image="m.png"))
    (tmp_path / "m.png").write_bytes(b"not a png at all")
    with pytest.raises(InputError, match="m.png"):
        load_map(_yaml(tmp_path, image="m.png"))


@pytest.mark.parametrize(
    "text, words",
    [
        ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "truncated"),
        ("type octile\nheight 1\nwidth 2\nmap\n..\n..\n", "size mismatch"),
        ("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "row 2 has 2 characters"),
        ("type octile\nheight 1\nwidth 2\nmap\n.x\n", "unknown terrain character 'x'"),
        ("type octile\nheight two\nwidth 2\nmap\n..\n", "'height' must be an integer"),
        ("type octile\nheight 0\nwidth 2\nmap\n", "'height' must be positive"),
        ("type octile\nwidth 2\nmap\n..\n", "missing header field 'height'"),
        ("type octile\nheight 1\nwidth 2\n", "missing 'map' line"),
        ("hello world again\n", "unexpected header line"),
    ],
)
def test_bad_movingai(tmp_path, text, words):
    p = tmp_path / "m.map"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_map(p)
    assert words in str(info.value) and "m.map" in str(info.value)


def test_unknown_extension_and_missing_movingai(tmp_path):
    with pytest.raises(InputError, match="unknown map format"):
        load_map(tmp_path / "m.txt")
    with pytest.raises(InputError, match="map file not found"):
        load_map(tmp_path / "m.map")
    with pytest.raises(InputError, match="unknown map format"):
        save_map(_grid(), tmp_path / "m.txt")


def test_bad_zip_name():
    for name in ["", "../evil", "a/b", "x.yaml"]:
        with pytest.raises(InputError, match="map name"):
            ros_map_zip_bytes(_grid(), name)


# --- no partial files --------------------------------------------------------------


def test_failed_save_leaves_no_files(tmp_path, monkeypatch):
    def boom(_grid):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(mapio, "ros_yaml_text", lambda g, n, endpoints=None: boom(g))
    with pytest.raises(RuntimeError):
        save_ros_map(_grid(), tmp_path / "m.yaml")
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_old_pair(tmp_path, monkeypatch):
    old = _grid(5)
    save_ros_map(old, tmp_path / "m.yaml")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    real_write = type(tmp_path).write_bytes
    calls = []

    def flaky_write(self, data):
        calls.append(self)
        if len(calls) == 2:  # the YAML, after the image was written
            raise OSError(28, "No space left on device")
        return real_write(self, data)

    monkeypatch.setattr(type(tmp_path), "write_bytes", flaky_write)
    with pytest.raises(OSError):
        save_ros_map(_grid(6), tmp_path / "m.yaml")
    monkeypatch.undo()
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert after == before
    assert np.array_equal(load_ros_map(tmp_path / "m.yaml").occupied, old.occupied)


def test_wrong_extension_for_save(tmp_path):
    with pytest.raises(InputError, match=".yaml or .yml"):
        save_ros_map(_grid(), tmp_path / "m.pgm")
    with pytest.raises(InputError, match=".map"):
        save_movingai(_grid(), tmp_path / "m.yaml")
    with pytest.raises(InputError, match="pgm or png"):
        save_ros_map(_grid(), tmp_path / "m.yaml", image_format="bmp")
    assert list(tmp_path.iterdir()) == []


def test_yaw_is_ignored_with_a_one_line_warning(tmp_path, capsys):
    _pgm(tmp_path)
    g = load_map(_yaml(tmp_path, origin="[1.0, 2.0, 0.5]"))
    err = capsys.readouterr().err
    assert g.origin_xy == (1.0, 2.0)
    assert "yaw" in err and err.count("\n") == 1


# --- properties --------------------------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(
    h=st.integers(1, 12),
    w=st.integers(1, 12),
    seed=st.integers(0, 10_000),
    res=st.sampled_from([0.05, 0.1, 0.25, 1.0]),
    ox=st.floats(-100, 100, allow_nan=False),
    oy=st.floats(-100, 100, allow_nan=False),
)
def test_any_grid_survives_both_formats(tmp_path_factory, h, w, seed, res, ox, oy):
    d = tmp_path_factory.mktemp("rt")
    grid = OccupancyGrid(np.random.default_rng(seed).random((h, w)) < 0.5, res, (ox, oy))
    save_ros_map(grid, d / "m.yaml")
    back = load_map(d / "m.yaml")
    assert np.array_equal(back.occupied, grid.occupied)
    assert back.resolution_m == res and back.origin_xy == grid.origin_xy
    save_movingai(grid, d / "m.map")
    assert np.array_equal(load_map(d / "m.map", resolution_m=res).occupied, grid.occupied)


def test_awkward_names_and_yaml_1_1_floats(tmp_path):
    g = OccupancyGrid(np.eye(4, dtype=bool), 1e-5 * 1000, (1e-05, -2e21))
    p = tmp_path / "my map: #1.yaml"
    save_ros_map(g, p)
    back = load_map(p)
    assert np.array_equal(back.occupied, g.occupied) and back.origin_xy == g.origin_xy
    # Written by a YAML 1.2 tool: exponent without a dot is still a number.
    save_ros_map(g, tmp_path / "a.yaml")
    _yaml(tmp_path, image="a.pgm", resolution="1e-2", origin="[1e-3, 0, 0]")
    assert load_map(tmp_path / "m.yaml").resolution_m == 0.01
