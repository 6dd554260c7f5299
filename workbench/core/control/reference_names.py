"""Any reference trajectory by the name a user gives it: a built-in, ``family:SEED`` or a CSV file.

    ref = reference_by_name("curve", cfg)       # straight | curve | s-curve | jump
    ref = reference_by_name("family:7", cfg)    # a member of the seeded reference family
    ref = reference_by_name("my_ref.csv")       # columns t,x,y,psi,v,kappa (header)

Above both ``references`` and ``reference_family``, which it reads.
"""

from __future__ import annotations

from pathlib import Path

from workbench.core.control.reference_family import family_member, parse_family_name
from workbench.core.control.references import BUILTIN_REFERENCES, builtin_reference, load_reference_csv
from workbench.core.trajectory import Trajectory
from workbench.errors import InputError


def reference_by_name(name: str, config=None) -> Trajectory:
    """A built-in reference by name, ``family:SEED``, or a CSV file if ``name`` ends in .csv or is a file."""
    if name in BUILTIN_REFERENCES:
        return builtin_reference(name, config)
    seed = parse_family_name(name)
    if seed is not None:
        return family_member(seed, config).trajectory
    if name.lower().endswith(".csv") or Path(name).exists():
        return load_reference_csv(name)
    raise InputError(f"unknown reference '{name}' (choose from {', '.join(BUILTIN_REFERENCES)}, family:SEED or a .csv file)")
