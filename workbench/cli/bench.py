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
    for name, (module_name, experiment_help) in EXPERIMENTS.items():
        q = kinds.add_parser(name, help=experiment_help)
        module = importlib.import_module(module_name)
        module.add_arguments(q)
        q.set_defaults(func=module.main)
