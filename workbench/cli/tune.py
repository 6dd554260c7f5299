"""`workbench tune`: PSO tuning (eq. 4-5) of a controller's gains on simulated runs.

    workbench tune --controller adaptive --particles 30 --iterations 120 --workers 2 --out tuned.toml
    workbench tune --controller adaptive --scheduler tcp://10.0.0.5:8786 --out tuned.toml
    workbench tune --controller adaptive --out tuned.toml --resume tuned_checkpoint.json   # after Ctrl-C
    workbench tune --controller fixed --references straight,curve,s-curve,jump,family:1000-1003 --out f.toml

Writes ``tuned.toml`` (a partial config with only the tuned keys; use it with --config,
every other parameter keeps its default),
``tuned_history.csv`` (iteration, best_J, mean_J) and ``tuned_history.png`` (best J
against iteration) next to it. All three are written atomically. While it runs, the swarm
is checkpointed after every iteration to ``tuned_checkpoint.json`` (removed at the end);
``--resume`` with that file and the same options continues to the same result.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

from workbench.bench.args import add_backend_arguments
from workbench.cli.common import add_config_arg, add_seed_arg, print_json


def register(sub, help_text: str) -> None:
    from workbench.core.control.registry import tunable_controller_names

    p = sub.add_parser("tune", help=help_text)
    p.add_argument("--controller", default="adaptive", choices=tunable_controller_names(), help="default: adaptive")
    p.add_argument("--particles", type=int, default=None, help="swarm size (default: pso.particles, 30)")
    p.add_argument("--iterations", type=int, default=None, help="iterations (default: pso.iterations, 120)")
    add_backend_arguments(p)
    add_seed_arg(p)
    add_config_arg(p)
    p.add_argument("--references", default="straight,curve,s-curve,jump", metavar="NAMES",
                   help="training references, comma-separated: built-ins, family:SEED, family:A-B "
                   "(default straight,curve,s-curve,jump)")
    p.add_argument("--sim-seeds", type=int, default=1, metavar="N", help="simulation seeds 0..N-1 per reference (default 1)")
    p.add_argument("--out", required=True, metavar="tuned.toml", help="where to write the tuned config")
    p.add_argument("--resume", metavar="CHECKPOINT", help="continue the run that wrote this checkpoint "
                   "(tuned_checkpoint.json beside --out), started with the same options")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.set_defaults(func=main)


def _plot_png(history_best, history_mean, title: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=100)
    ax.plot(range(len(history_best)), history_best, label="best J")
    ax.set_xlabel("iteration")
    ax.set_ylabel("J (eq. 4)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def checkpoint_path(out: Path) -> Path:
    """``tuned.toml`` -> ``tuned_checkpoint.json``: where the swarm is saved every iteration."""
    return out.with_name(out.stem + "_checkpoint.json")


def main(args) -> int:
    from workbench.bench.executors import backend_from_args
    from workbench.bench.tuning import tune_controller, tuned_toml
    from workbench.config import get_value, load_config
    from workbench.core.control.reference_family import parse_reference_list
    from workbench.core.control.registry import controller_entry
    from workbench.errors import InputError
    from workbench.fileio import write_bytes_atomic, write_text_atomic

    out = Path(args.out)
    if out.suffix.lower() != ".toml":
        raise InputError(f"--out must name a .toml file, got {out}")
    if args.sim_seeds < 1:
        raise InputError("--sim-seeds must be at least 1")
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    references = parse_reference_list(args.references)
    cfg = load_config(args.config)
    checkpoint = checkpoint_path(out)
    try:
        with backend_from_args(args) as backend:
            res = tune_controller(args.controller, cfg, particles=args.particles, iterations=args.iterations,
                                  backend=backend, seed=args.seed, sim_seeds=range(args.sim_seeds), progress=True,
                                  checkpoint=checkpoint, resume=Path(args.resume) if args.resume else None,
                                  references=references)
    except KeyboardInterrupt:
        if checkpoint.exists():
            print(f"\nthe swarm is saved in {checkpoint}: the same command with --resume {checkpoint} continues",
                  file=sys.stderr)
        raise
    particles = args.particles if args.particles is not None else cfg.pso.particles
    iterations = args.iterations if args.iterations is not None else cfg.pso.iterations
    header = (
        f"# workbench tune --controller {args.controller} --particles {particles} --iterations {iterations}"
        f" --seed {args.seed} --sim-seeds {args.sim_seeds} --references {','.join(references)}"
        + (f" --config {args.config}" if args.config else "") + "\n"
        f"# J (eq. 4, references {', '.join(references)}): {res.default_cost:.6g} (configured) -> {res.best_cost:.6g} (tuned)\n"
    )
    held = controller_entry(args.controller).held_parameters
    write_text_atomic(out, tuned_toml(res.parameters + held, [*res.best_position, *(get_value(cfg, p) for p in held)],
                                      header))
    stem = out.with_suffix("")
    csv_path = Path(f"{stem}_history.csv")
    png_path = Path(f"{stem}_history.png")
    rows = ["iteration,best_J,mean_J"] + [f"{i},{b:.9g},{m:.9g}" for i, (b, m) in enumerate(zip(res.history_best, res.history_mean))]
    write_text_atomic(csv_path, "\n".join(rows) + "\n")
    write_bytes_atomic(png_path, _plot_png(res.history_best, res.history_mean, f"PSO tuning: {args.controller}"))
    checkpoint.unlink(missing_ok=True)
    summary = {
        "controller": args.controller,
        "default_J": res.default_cost,
        "tuned_J": res.best_cost,
        "evaluations": res.evaluations,
        "parameters": {p: float(v) for p, v in zip(res.parameters, res.best_position)},
        "out": str(out),
        "history_csv": str(csv_path),
        "history_png": str(png_path),
    }
    if args.json:
        print_json(summary)
    else:
        for p, v in summary["parameters"].items():
            print(f"{p:20s} {v:.4f}")
        print(f"J: {res.default_cost:.6g} (configured) -> {res.best_cost:.6g} (tuned), {res.evaluations} evaluations")
        print(f"wrote {out}, {csv_path}, {png_path}")
    return 0
