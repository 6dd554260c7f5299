"""Argument parsing shared by the experiments."""

from __future__ import annotations

from workbench.errors import InputError


def parse_densities(text: str) -> list[float]:
    """``"15,25"`` -> [15.0, 25.0]: obstacle densities in percent, each in (0, 60]."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--densities must be comma-separated percentages, got '{text}'") from None
    if not values or any(not (0 < v <= 60) for v in values):
        raise InputError(f"--densities must be percentages in (0, 60], got '{text}'")
    return values
