"""`workbench bench planning|navigation|tracking`: the paper's experiments."""

from __future__ import annotations

import importlib

EXPERIMENTS = {
    "planning": ("workbench.bench.planning", "global planners on random maps (section 4.1, Fig. 5)"),
    "navigation": ("workbench.bench.navigation", "closed-loop success against density with movers (Fig. 5)"),
    "tracking": ("workbench.bench.tracking", "the three scenarios of section 4.2 (Table 6, Fig. 6) and ablations"),
}


def register(sub, help_text: str) -> None:
    p = sub.add_parser("bench", help=help_text)
    kinds = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True)
    for name, (module_name, help_text) in EXPERIMENTS.items():
        q = kinds.add_parser(name, help=help_text)
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:  # an experiment whose module is missing stays listed but says why
            q.set_defaults(func=lambda args, exc=exc: _missing(exc))
            continue
        module.add_arguments(q)
        q.set_defaults(func=module.main)


def _missing(exc) -> int:
    from workbench.errors import WorkbenchError

    raise WorkbenchError(f"this experiment is not available: {exc}")
