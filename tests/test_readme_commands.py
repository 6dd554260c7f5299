"""Every example command line in the READMEs runs, so that an example cannot rot.

The example lines are the indented ``workbench ...`` lines of README.md, maps/README.md
and tuned/README.md. Each runs as its own process of this checkout (``python -m
workbench``) from the repository root, shrunk where it takes a size (one trial, one
density, a two-particle swarm) and with its outputs moved into a temporary folder;
``serve`` is started, its page fetched and stopped. Only lines that need what this test
does not have (a Dask scheduler at ``HOST``, the files of a downloaded comparison) are
skipped, with that reason.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
READMES = ("README.md", "maps/README.md", "tuned/README.md")

# Options whose value is a size: the smallest that still runs the whole command.
SHRINK = {"--trials": "1", "--runs": "1", "--particles": "2", "--iterations": "1", "--sim-seeds": "1", "--workers": "1"}
OUTPUTS = ("--out", "--record", "--ompl-log")  # written under the test's tmp folder instead
SKIP = {"HOST": "needs a Dask scheduler at HOST:8786 (the cluster path is tested in tests/bench/test_distributed.py)",
        "comparison-": "runs in the folder of a downloaded comparison (tests/ui/test_browser_compare.py parses its files)"}
SERVE_READY_S = 90.0


def readme_commands() -> list[tuple[str, str]]:
    """(readme, command line) of every indented ``workbench`` example, comments cut off;
    a shell ``for`` loop's body runs with the loop's first value."""
    out = []
    for name in READMES:
        loop_value = {}
        for line in (ROOT / name).read_text().splitlines():
            loop = re.match(r"^ {4,}for (\w+) in (\S+)", line)
            if loop:
                loop_value = {loop.group(1): loop.group(2)}
            if not re.match(r"^ {4,}workbench ", line):
                continue
            text = line.split("  #")[0].strip()
            for var, value in loop_value.items():
                text = text.replace(f"${var}", value)
            out.append((name, text))
    return out


def test_the_readmes_have_examples():
    # A change of layout that hides them from the extraction would let every example rot.
    commands = [c for _, c in readme_commands()]
    assert len(commands) >= 15, commands
    assert any(c.startswith("workbench serve") for c in commands)


def runnable(command: str, tmp: Path) -> list[str]:
    """The argv of ``command`` for this checkout, shrunk and writing into ``tmp``."""
    args = shlex.split(command)[1:]
    for i, a in enumerate(args[:-1]):
        value = args[i + 1]
        if a in SHRINK:
            args[i + 1] = SHRINK[a]
        elif a == "--densities":
            args[i + 1] = value.split(",")[0]
        elif a in OUTPUTS:
            args[i + 1] = str(tmp / value)
    return [sys.executable, "-m", "workbench", *args]


def _cases():
    for readme, command in readme_commands():
        marks = [pytest.mark.skip(reason=why) for key, why in SKIP.items() if key in command]
        yield pytest.param(command, id=f"{readme}: {command}", marks=marks)


@pytest.mark.parametrize("command", list(_cases()))
def test_readme_command_runs(command, tmp_path):
    argv = runnable(command, tmp_path)
    if argv[3] == "serve":
        _serve_and_fetch(argv)
        return
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{command}\nexit {done.returncode}\n{done.stderr[-2000:]}"
    assert "Traceback" not in done.stderr


def _serve_and_fetch(argv: list[str]) -> None:
    if "--port" not in argv:
        argv += ["--port", "0"]  # the README's default port may be taken by another server here
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = None
        for line in proc.stdout:  # viser's banner, then "workbench: SOURCE with METHOD at URL"
            url = re.match(r"workbench: .* at (http://\S+)", line)
            if url:
                break
        assert url, f"no URL printed; stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
        deadline = time.monotonic() + SERVE_READY_S
        while True:
            try:
                with urllib.request.urlopen(url.group(1), timeout=10) as page:
                    assert page.status == 200 and b"<html" in page.read().lower()
                break
            except OSError:
                assert proc.poll() is None and time.monotonic() < deadline, "the server did not answer"
                time.sleep(0.5)
        assert proc.poll() is None, "the server stopped on its own"
    finally:
        proc.terminate()
        proc.wait(timeout=30)
