"""A picture of a few members of the reference family (the README's figure).

    python -m workbench.bench.family_plot [--seeds 0-5] [--out docs/reference_family.png]

Each panel is one member, drawn in the plane and coloured by reference speed, with its
sideways jumps (o) and heading jumps (x) marked.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from workbench.core.control.reference_family import family_member, parse_seed_range
from workbench.errors import WorkbenchError
from workbench.fileio import atomic_path


def plot_members(seeds, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    seeds = list(seeds)
    cols = min(3, len(seeds))
    rows = -(-len(seeds) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    for ax in axes.flat[len(seeds):]:
        ax.set_axis_off()
    for ax, seed in zip(axes.flat, seeds):
        m = family_member(seed)
        t = m.trajectory
        sc = ax.scatter(t.x_m, t.y_m, c=t.v_mps, s=2, cmap="RdYlGn", vmin=0.0, vmax=float(np.max(t.v_mps)))
        for j in m.jumps:
            marker = "o" if j.kind == "sideways" else "x"
            ax.plot(t.x_m[j.index], t.y_m[j.index], marker, color="k", ms=7, mfc="none")
        stops = np.flatnonzero(t.v_mps[1:-1] < 1e-9) + 1
        ax.plot(t.x_m[stops], t.y_m[stops], "s", color="b", ms=5, mfc="none")
        ax.set_title(f"{m.name}: {len(m.pieces)} pieces, {t.duration_s:.0f} s", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.tick_params(labelsize=7)
        fig.colorbar(sc, ax=ax, fraction=0.04, pad=0.02).set_label("v m/s", fontsize=7)
    fig.suptitle("reference family: o sideways jump, x heading jump, square stop", fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="0-5", metavar="A-B", help="family seeds to draw (default 0-5)")
    p.add_argument("--out", default="docs/reference_family.png", help="PNG to write (default docs/reference_family.png)")
    args = p.parse_args()
    try:
        plot_members(parse_seed_range(args.seeds, "--seeds"), Path(args.out))
    except WorkbenchError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
