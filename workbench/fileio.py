"""File I/O with the project's error messages: atomic output (a file is written whole or
not at all) and TOML input that fails with one line naming the file."""

from __future__ import annotations

import os
import tempfile
import tomllib
from contextlib import contextmanager
from pathlib import Path

from workbench.errors import InputError


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; rename it into place only on success."""
    path = Path(path)
    if path.parent and not path.parent.exists():
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create directory {path.parent}: {exc.strerror}") from None
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    # mkstemp creates 0600; give the file the mode a plain open() would (0666 minus umask).
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def check_writable(path: str | Path, what: str) -> None:
    """InputError naming ``what`` unless ``atomic_path`` could write ``path``: for outputs
    written after long work, so a bad path fails before the work, not after it. Leaves
    nothing behind (missing directories are not created here)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"cannot write {what} {path}: is a directory")
    nearest = next(p for p in path.absolute().parents if p.exists())
    if not nearest.is_dir():
        raise InputError(f"cannot write {what} {path}: {nearest} is not a directory")
    # Creating a file is the test that answers for permissions, ACLs and read-only mounts alike.
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=nearest)
    except OSError as exc:
        raise InputError(f"cannot write {what} {path}: {exc.strerror}") from None
    os.close(fd)
    os.unlink(probe)


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text_atomic(path: str | Path, text: str) -> None:
    write_bytes_atomic(path, text.encode())


def read_input_bytes(path: str | Path, what: str, missing_hint: str = "") -> bytes:
    """The bytes of an input file; InputError naming ``what`` and the file if it is missing,
    a directory or unreadable (``missing_hint`` is appended when it is missing)."""
    path = Path(path)
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}{missing_hint}") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, not a {what}") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None


def read_toml(path: str | Path, what: str, missing_hint: str = "") -> dict:
    """The TOML table in ``path``; InputError naming ``what`` and the file if it is missing,
    unreadable or not TOML (``missing_hint`` is appended when it is missing)."""
    data = read_input_bytes(path, what, missing_hint)
    try:
        return tomllib.loads(data.decode())
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{what} {path}: not valid TOML: {exc}") from None
