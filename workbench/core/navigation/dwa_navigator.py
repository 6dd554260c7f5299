"""move_base's classic pairing, the dwa-fixed baseline: a global path followed through the DWA.

The supervisor keeps a grid A* path (replanned globally on blockage). Every planning
period the DWA local planner (eq. 11's rollouts scored against that path) picks a
rollout, and the fixed-gain tracker follows the chosen rollout until the next period.
The tracking error is measured against the global path: the 2 s rollout is re-chosen
every 50 ms, so the error to it says nothing::

    nav = DwaNavigator(method_spec("dwa-fixed"), config, seed=[0, 1])
    nav.reset(0.0, sensed, fields, movers, goal_xy)
    nav.plan_step(t_s, sensed, fields, movers)     # nav.reference: the chosen rollout
    nav.error_reference                            # the A* path
"""

from __future__ import annotations

import numpy as np

from workbench.core.maps.fields import StaticFields
from workbench.core.navigation.supervised import SupervisedNavigator
from workbench.core.planning.local_planner import plan_local
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command, RobotState

# Below this chosen speed the rollout is a turn on the spot: nothing to track, the DWA's
# command goes to the robot directly.
_TRACKABLE_SPEED_MPS = 0.05


class DwaNavigator(SupervisedNavigator):
    """Global path + DWA every planning period + the controller on the chosen rollout."""

    def _clear(self) -> None:
        super()._clear()
        self.guide: Trajectory | None = None  # the global path the DWA follows
        self._direct: Command | None = None  # the DWA's own command when there is no rollout to track

    @property
    def error_reference(self) -> Trajectory | None:
        return self.guide

    def _follow(self, reference: Trajectory) -> None:
        if reference is not self.guide:
            self.guide = reference
            self._adopted.append(reference)

    def _plan_locally(self, t_s: float, sensed: RobotState, fields: StaticFields, movers) -> None:
        """The DWA picks a rollout along the global path; the controller follows it."""
        guide = self.guide
        if guide is None:
            return
        lp = plan_local((sensed.x_m, sensed.y_m, sensed.psi_rad), sensed.v_mps, sensed.w_radps, fields,
                        self.config, target_xy=None, reference_xy=guide.xy,
                        reference_psi=guide.psi_rad, movers=movers)
        self.local_plan = lp
        best = int(lp.best)
        if best < 0:  # nothing safe: the planner's own fallback (brake, turn away)
            self._direct = lp.command
            return
        v, w = float(lp.command.v_mps), float(lp.command.w_radps)
        roll = np.asarray(lp.rollouts[best], float)
        if v < _TRACKABLE_SPEED_MPS or len(roll) < 2:
            self._direct = Command(v, w)
            return
        self._direct = None
        t = t_s + self.config.local_planner.rollout_dt_s * np.arange(len(roll))
        kappa = np.full(len(roll), w / v)
        self._set_reference(Trajectory(t, roll[:, 0].copy(), roll[:, 1].copy(), roll[:, 2].copy(),
                                       np.full(len(roll), v), kappa))

    def _command(self, sensed: RobotState) -> Command:
        if self._direct is not None:
            return self._direct
        return super()._command(sensed)
