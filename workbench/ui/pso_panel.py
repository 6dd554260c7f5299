"""The "PSO tuning" folder: size presets, run, progress with ETA, stop, apply.

The PSO runs in a worker process (``workbench.ui.tuning_worker``) while the sim goes
on. The progress counts evaluations (one simulated tracking run each: a particle on one
of the tuning references) and estimates the time left from the rate so far. "Stop"
ends it as *cancelled*, keeping the swarm's best so far, which "Apply best so far"
applies like a finished run's result::

    pso_progress_text(120, 14520, 95.0, 3.21)
    # '120 / 14,520 evaluations (0.8 %) · 1.6 min elapsed · ETA 3.2 h · best J so far **3.21**'
"""

from __future__ import annotations

import math
import time

import numpy as np

from workbench.bench.tuning import TUNING_REFERENCES
from workbench.config import Config
from workbench.errors import WorkbenchError
from workbench.ui.notify import notify_error

# (label, particles, iterations): a few minutes here, and the paper's swarm (section 3.3).
PSO_PRESETS = (("Quick (6 × 10)", 6, 10), ("Paper (30 × 120)", 30, 120))


def pso_evaluations(particles: int, iterations: int) -> int:
    """Simulated runs of one tuning: the initial swarm and every iteration, on every reference."""
    return (iterations + 1) * particles * len(TUNING_REFERENCES)


def duration_text(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def pso_progress_text(done: int, total: int, elapsed_s: float, best_j: float) -> str:
    """Evaluations done of total, elapsed time, the ETA from the rate so far and the best J."""
    eta = elapsed_s * (total - done) / done if done > 0 else math.nan
    best = f"**{best_j:.4g}**" if math.isfinite(best_j) else "-"
    return (f"{done:,} / {total:,} evaluations ({100.0 * done / max(total, 1):.1f} %) · "
            f"{duration_text(elapsed_s)} elapsed · ETA {duration_text(eta)} · best J so far {best}")


class PsoPanel:
    """Builds the folder; ``on_applied(config)`` runs after tuned gains were applied (to show them)."""

    def __init__(self, gui, server, session, tuner, guard, on_applied):
        from workbench.ui.tuning_worker import TuningCancelled

        self._cancelled_type = TuningCancelled
        self.server, self.session, self.tuner, self.on_applied = server, session, tuner, on_applied
        self._started = 0.0
        self._best: tuple[Config, float] | None = None  # a stopped run's best so far, until applied
        with gui.add_folder("PSO tuning", expand_by_default=False):
            self.presets = {label: gui.add_button(label) for label, _, _ in PSO_PRESETS}
            self.button = gui.add_button("Run PSO")
            self.stop = gui.add_button("Stop PSO", disabled=True)
            self.progress = gui.add_progress_bar(0.0)
            self.text = gui.add_markdown(self._idle_text())
            self.apply = gui.add_button("Apply best so far", disabled=True)
        for (label, particles, iterations) in PSO_PRESETS:
            self.presets[label].on_click(guard(lambda e, n=particles, k=iterations: self.use_preset(n, k)))
        self.button.on_click(guard(self._on_run))
        self.stop.on_click(guard(lambda e: self.tuner.cancel()))
        self.apply.on_click(guard(lambda e: self._apply_best()))

    def _idle_text(self) -> str:
        pso = self.session.config.pso
        return (f"Tunes the gains of the current method's controller with the PSO settings above "
                f"({pso.particles} × {pso.iterations}: {pso_evaluations(pso.particles, pso.iterations):,} "
                "simulated runs); the sim keeps running.")

    def use_preset(self, particles: int, iterations: int) -> None:
        self.session.set_param("pso.particles", particles)
        self.session.set_param("pso.iterations", iterations)
        self.on_applied(self.session.config)
        self.show_size()

    def show_size(self) -> None:
        """The swarm size in force and its number of runs (unless a run is going or its result shows)."""
        if not self.tuner.running and self._best is None:
            self.text.content = self._idle_text()

    def _on_run(self, event) -> None:
        if self.tuner is None:
            raise WorkbenchError("PSO tuning is not available in this build")
        self.tuner.start(self.session.config, on_progress=self._on_progress, on_done=self._on_done,
                         method=self.session.method)
        self._started = time.monotonic()
        self._best = None
        self.button.disabled = True
        self.stop.disabled = False
        self.apply.disabled = True
        self.progress.value = 0.0
        pso = self.session.config.pso
        self.text.content = (f"Tuning the {self.session.method} controller: 0 / "
                             f"{pso_evaluations(pso.particles, pso.iterations):,} evaluations...")

    def _on_progress(self, done: int, total: int, best_j: float) -> None:
        self.progress.value = float(np.clip(100.0 * done / max(total, 1), 0.0, 100.0))
        self.text.content = pso_progress_text(done, total, time.monotonic() - self._started, best_j)

    def _on_done(self, cfg: Config | None, best_j: float, error: BaseException | None) -> None:
        self.button.disabled = False
        self.stop.disabled = True
        if isinstance(error, self._cancelled_type):
            if error.config is None:
                self.text.content = (f"PSO cancelled after {error.done:,} of {error.total:,} evaluations, "
                                     "before its first iteration ended: nothing to apply.")
                return
            self._best = (error.config, error.best_j)
            self.apply.disabled = False
            self.text.content = (f"PSO cancelled after {error.done:,} of {error.total:,} evaluations. "
                                 f"Best J so far = **{error.best_j:.4g}**; apply it with the button below.")
            return
        if error is not None:
            self.text.content = f"Failed: {error}"
            notify_error(self.server, None, error)
            return
        self._apply(cfg)
        self.progress.value = 100.0
        self.text.content = f"Done. Best J = **{best_j:.4g}**; applied."

    def _apply_best(self) -> None:
        if self._best is None:
            raise WorkbenchError("no stopped PSO run to apply")
        cfg, best_j = self._best
        self._apply(cfg)
        self._best = None
        self.apply.disabled = True
        self.text.content = f"Applied the best so far (J = **{best_j:.4g}**)."

    def _apply(self, cfg: Config) -> None:
        self.session.set_config(cfg, as_edits=True)  # only the tuned gains change: the run goes on
        self.on_applied(cfg)
