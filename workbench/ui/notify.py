"""Errors as notifications in the page: a callback that raises tells the user, and the server goes on."""

from __future__ import annotations

import sys
import traceback

from workbench.errors import WorkbenchError


def guarded(server, fn):
    """Wrap a viser callback: any exception becomes a notification in the page."""

    def wrapper(event=None, *args):
        try:
            return fn(event, *args)
        except Exception as exc:  # noqa: BLE001
            notify_error(server, getattr(event, "client", None), exc)
            return None

    return wrapper


def notify_error(server, client, exc: BaseException) -> None:
    title = "Invalid input" if isinstance(exc, WorkbenchError) else "Error"
    text = str(exc).strip().splitlines()
    body = text[0] if text else type(exc).__name__
    if not isinstance(exc, WorkbenchError):
        body = f"{type(exc).__name__}: {body}"
        traceback.print_exception(exc, file=sys.stderr)
    targets = [client] if client is not None else list(server.get_clients().values())
    for c in targets:
        c.add_notification(title, body, color="red", auto_close_seconds=8.0)
