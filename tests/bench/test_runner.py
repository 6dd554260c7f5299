from concurrent.futures import ThreadPoolExecutor

from workbench.bench.report import markdown_table, write_csv
from workbench.bench.runner import run_trials


def square(spec):
    return {"x": spec["x"], "y": spec["x"] ** 2}


def test_rows_in_spec_order_for_every_executor():
    specs = [{"x": i} for i in range(7)]
    expected = [square(s) for s in specs]
    assert run_trials(square, specs, workers=1) == expected
    assert run_trials(square, specs, workers=2) == expected
    with ThreadPoolExecutor(3) as pool:
        assert run_trials(square, specs, executor=pool) == expected


def test_csv_and_markdown(tmp_path):
    write_csv(tmp_path / "r.csv", [{"a": 1, "b": float("nan")}, {"a": 2.5, "c": "z"}])
    assert (tmp_path / "r.csv").read_text().splitlines() == ["a,b,c", "1,,", "2.5,,z"]
    md = markdown_table(["m", "v"], [["ipc", 0.12345], ["rrt", float("nan")]])
    assert "| ipc | 0.123 |" in md and "| rrt | – |" in md
