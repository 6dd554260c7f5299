"""Replay of a recorded run (``workbench run --record``) with a time slider (filled in below)."""

from __future__ import annotations


class ReplayControls:
    def __init__(self):
        self.active = False


def attach_replay(server, session, layers, guard) -> ReplayControls:
    return ReplayControls()
