"""The PSO-tuned controller parameters kept in the repository's ``tuned/`` directory.

``tuned/<file>`` (the ``tuned_file`` of the controller's registration in
``workbench.core.control.registry``) is a partial config written by ``workbench tune``:
only the keys that controller's PSO tuned. Overlay it on whatever
config a run uses, so that each method runs with its own tuned parameters::

    cfg = with_tuned(cfg, "adaptive")              # tuned/adaptive.toml over cfg
    ctrl = make_controller("adaptive", cfg)
    cfg = with_tuned(cfg, "pid", path="my.toml")   # any partial TOML

From the command line the same file is a plain ``--config`` (on top of the defaults):
``workbench track --reference jump --controller adaptive --config tuned/adaptive.toml``.
"""

from __future__ import annotations

from pathlib import Path

from workbench.config import Config, config_from_dict, config_to_dict
from workbench.core.control.registry import controller_entry
from workbench.errors import InputError
from workbench.fileio import read_toml

TUNED_DIR = Path(__file__).resolve().parents[3] / "tuned"


def tuned_path(controller: str) -> Path:
    """Where the repository keeps ``controller``'s tuned parameters."""
    return TUNED_DIR / controller_entry(controller).tuned_file


def with_tuned(cfg: Config, controller: str, path: str | Path | None = None) -> Config:
    """``cfg`` with the keys of a partial TOML (default: ``tuned_path(controller)``) replaced
    where ``cfg`` still holds the default: tuned values replace defaults, never a value the
    user chose (a ``--config`` file, a slider in the browser).

    InputError if the file is missing, is not TOML, or names a key the config lacks or a
    value outside its bounds.
    """
    path = Path(path) if path is not None else tuned_path(controller)
    data = read_toml(path, "tuned parameters", f" (write them with `workbench tune --controller {controller} --out {path}`)")
    merged = config_to_dict(cfg)
    defaults = config_to_dict(Config())
    for section, values in data.items():
        if section not in merged or not isinstance(values, dict):
            raise InputError(f"{path}: unknown config section [{section}]")
        for key, value in values.items():
            if key not in merged[section]:
                raise InputError(f"{path}: unknown config key {section}.{key}")
            if merged[section][key] == defaults[section][key]:
                merged[section][key] = value
    return config_from_dict(merged)
