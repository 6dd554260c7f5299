"""File I/O with the project's error messages: atomic output (a file is written whole or
not at all), and input: every reader opens its file through :func:`read_input_bytes` or
:func:`open_input`, which refuse anything but a regular file within the size limit
(:mod:`workbench.limits`), and TOML that fails with one line naming the file."""

from __future__ import annotations

import os
import stat
import tempfile
import tomllib
from contextlib import contextmanager
from pathlib import Path

from workbench.errors import InputError
from workbench.limits import check_file_size, max_file_bytes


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


def _check_input(path: Path, what: str, missing_hint: str) -> None:
    """InputError unless ``path`` is a regular file within the file-size limit: a pipe,
    a device (``/dev/zero``) or a huge file would otherwise be read until memory runs out."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}{missing_hint}") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{path}: is a directory, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{path}: not a regular file, cannot be a {what}")
    check_file_size(st.st_size, f"{what} {path}")


@contextmanager
def open_input(path: str | Path, what: str, missing_hint: str = "", text: bool = False):
    """An input file opened for streaming (binary, or text with universal newlines), after
    the checks of :func:`read_input_bytes`; for readers that parse as they go."""
    path = Path(path)
    _check_input(path, what, missing_hint)
    try:
        f = path.open("r", newline="", encoding="utf-8") if text else path.open("rb")
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    with f:
        yield f


def read_input_bytes(path: str | Path, what: str, missing_hint: str = "") -> bytes:
    """The bytes of an input file; InputError naming ``what`` and the file if it is missing,
    a directory, not a regular file, over the size limit or unreadable (``missing_hint`` is
    appended when it is missing). At most the limit is read, even if the file grows."""
    path = Path(path)
    cap = max_file_bytes()
    with open_input(path, what, missing_hint) as f:
        try:
            data = f.read(cap + 1)
        except OSError as exc:
            raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    check_file_size(len(data), f"{what} {path}")
    return data


def parse_toml_text(text: str, label: str) -> dict:
    """The TOML table in ``text``; InputError naming ``label`` if it is not TOML, including
    nesting so deep that the parser runs out of stack."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{label}: not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(f"{label}: not valid TOML: nested too deeply") from None


def read_toml(path: str | Path, what: str, missing_hint: str = "") -> dict:
    """The TOML table in ``path``; InputError naming ``what`` and the file if it is missing,
    unreadable or not TOML (``missing_hint`` is appended when it is missing)."""
    data = read_input_bytes(path, what, missing_hint)
    try:
        text = data.decode()
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {path}: not valid TOML: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return parse_toml_text(text, f"{what} {path}")
