import json

import numpy as np
import pytest

import workbench.cli as cli
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapio import load_map, save_ros_map

SMALL = ["--size", "12", "10", "--start", "1", "1", "--goal", "11", "9"]


def test_random_writes_a_ros_pair_with_the_density(tmp_path, capsys):
    out = tmp_path / "r.yaml"
    code = cli.main(["maps", "random", "--density", "0.25", "--seed", "3", "--out", str(out), *SMALL, "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["files"] == [str(out), str(tmp_path / "r.pgm")]
    grid = load_map(out)
    assert grid.shape == (100, 120)
    assert abs(grid.occupied.mean() - 0.25) <= 0.01
    assert summary["occupied_fraction"] == pytest.approx(grid.occupied.mean())
    assert 0 < summary["free_fraction_inflated"] < 0.75


def test_random_same_seed_same_file(tmp_path):
    for name in ("a", "b"):
        out = str(tmp_path / f"{name}.yaml")
        assert cli.main(["maps", "random", "--density", "0.3", "--seed", "9", "--out", out, *SMALL]) == 0
    assert (tmp_path / "a.pgm").read_bytes() == (tmp_path / "b.pgm").read_bytes()


def test_random_movingai_output(tmp_path):
    assert cli.main(["maps", "random", "--density", "0.2", "--seed", "1", "--out", str(tmp_path / "r.map"), *SMALL]) == 0
    assert (tmp_path / "r.map").read_text().startswith("type octile\nheight 100\nwidth 120\nmap\n")


@pytest.mark.parametrize("density", ["0", "-0.1", "0.61", "25", "nan", "inf"])
def test_random_rejects_bad_density(tmp_path, capsys, density):
    out = tmp_path / "r.yaml"
    assert cli.main(["maps", "random", "--density", density, "--seed", "1", "--out", str(out), *SMALL]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --density") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_random_rejects_start_off_map(tmp_path, capsys):
    code = cli.main(["maps", "random", "--density", "0.2", "--out", str(tmp_path / "r.yaml"),
                     "--size", "12", "10", "--start", "20", "1", "--goal", "11", "9"])
    assert code == 2
    assert "start" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_random_rejects_bad_extension(tmp_path, capsys):
    assert cli.main(["maps", "random", "--density", "0.2", "--out", str(tmp_path / "r.png"), *SMALL]) == 2
    assert "--out" in capsys.readouterr().err


def test_info_text_and_json(tmp_path, capsys):
    occ = np.zeros((20, 40), bool)
    occ[:, :10] = True  # a quarter occupied
    save_ros_map(OccupancyGrid(occ, 0.1, (1.0, -2.0)), tmp_path / "m.yaml")
    assert cli.main(["maps", "info", str(tmp_path / "m.yaml")]) == 0
    text = capsys.readouterr().out
    assert "40 x 20 cells" in text and "occupied 25.00 %" in text
    assert cli.main(["maps", "info", str(tmp_path / "m.yaml"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["width_cells"] == 40 and info["height_cells"] == 20
    assert info["resolution_m"] == 0.1 and info["origin_xy"] == [1.0, -2.0]
    assert info["occupied_fraction"] == 0.25 and info["unknown_fraction"] == 0.0
    # Inflation by 0.35 m blocks 3 more columns (centres 0.1, 0.2, 0.3 m from the wall).
    assert info["free_fraction_inflated"] == pytest.approx(27 / 40)


def test_info_uses_the_config_inflation(tmp_path, capsys):
    save_ros_map(OccupancyGrid(np.eye(10, dtype=bool), 0.1), tmp_path / "m.yaml")
    (tmp_path / "c.toml").write_text("[map]\ninflation_radius_m = 0.0\n")
    assert cli.main(["maps", "info", str(tmp_path / "m.yaml"), "--json", "--config", str(tmp_path / "c.toml")]) == 0
    assert json.loads(capsys.readouterr().out)["free_fraction_inflated"] == pytest.approx(0.9)


@pytest.mark.parametrize("name, content, words", [
    ("missing.yaml", None, "map file not found"),
    ("bad.yaml", "image: x.pgm\nresolution: -1\norigin: [0, 0, 0]\n", "'resolution' must be positive"),
    ("bad.map", "type octile\nheight 2\nwidth 2\nmap\n..\n", "truncated"),
    ("bad.txt", "", "unknown map format"),
])
def test_info_bad_files(tmp_path, capsys, name, content, words):
    p = tmp_path / name
    if content is not None:
        p.write_text(content)
    assert cli.main(["maps", "info", str(p)]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and "Traceback" not in err


def test_convert_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    grid = OccupancyGrid(rng.random((30, 50)) < 0.3, 0.1)
    save_ros_map(grid, tmp_path / "a.yaml")
    assert cli.main(["maps", "convert", str(tmp_path / "a.yaml"), str(tmp_path / "b.map")]) == 0
    assert cli.main(["maps", "convert", str(tmp_path / "b.map"), str(tmp_path / "c.yaml")]) == 0
    back = load_map(tmp_path / "c.yaml")
    assert np.array_equal(back.occupied, grid.occupied) and back.resolution_m == 0.1
    assert cli.main(["maps", "convert", str(tmp_path / "b.map"), str(tmp_path / "d.yaml"), "--resolution", "0.05"]) == 0
    assert load_map(tmp_path / "d.yaml").resolution_m == 0.05


def test_convert_errors(tmp_path, capsys):
    assert cli.main(["maps", "convert", str(tmp_path / "none.yaml"), str(tmp_path / "o.map")]) == 2
    assert "not found" in capsys.readouterr().err
    save_ros_map(OccupancyGrid(np.zeros((3, 3), bool), 0.1), tmp_path / "a.yaml")
    assert cli.main(["maps", "convert", str(tmp_path / "a.yaml"), str(tmp_path / "a.yaml")]) == 2
    assert cli.main(["maps", "convert", str(tmp_path / "a.yaml"), str(tmp_path / "o.bmp")]) == 2
    assert cli.main(["maps", "convert", str(tmp_path / "a.yaml"), str(tmp_path / "o.map"), "--resolution", "nan"]) == 2
    assert not (tmp_path / "o.map").exists() and not (tmp_path / "o.bmp").exists()


def test_builtin_writes_the_shipped_files(tmp_path):
    from pathlib import Path

    assert cli.main(["maps", "builtin", "--out", str(tmp_path), "--only", "office", "--only", "warehouse"]) == 0
    shipped = Path(__file__).resolve().parents[2] / "maps"
    for name in ("office", "warehouse"):
        for ext in (".yaml", ".pgm"):
            assert (tmp_path / f"{name}{ext}").read_bytes() == (shipped / f"{name}{ext}").read_bytes()
    assert cli.main(["maps", "builtin", "--out", str(tmp_path), "--only", "mall"]) == 2


def test_info_reachability(tmp_path, capsys):
    occ = np.zeros((20, 40), bool)
    occ[:, 20:22] = True  # a wall across the map
    save_ros_map(OccupancyGrid(occ, 0.1), tmp_path / "m.yaml")
    base = ["maps", "info", str(tmp_path / "m.yaml"), "--json"]
    assert cli.main([*base, "--start", "0.5", "1", "--goal", "1.5", "1"]) == 0
    assert json.loads(capsys.readouterr().out)["reachable"] is True
    assert cli.main([*base, "--start", "0.5", "1", "--goal", "3.5", "1"]) == 0
    assert json.loads(capsys.readouterr().out)["reachable"] is False
    assert cli.main([*base, "--start", "2.05", "1", "--goal", "3.5", "1"]) == 2
    assert "start" in capsys.readouterr().err
    assert cli.main([*base, "--start", "0.5", "1"]) == 2
