"""The stack that tracks the supervisor's reference: ipc (and its ablations), rrtstar-pid, hybrid-astar-mpc.

The global planner's smoothed trajectory, kept and reconstructed by the Fig. 4
supervisor, is what the controller follows and what the tracking error is measured
against::

    nav = TrackingNavigator(method_spec("ipc"), config, seed=[0, 1], display=True)
    nav.reset(0.0, sensed, fields, movers, goal_xy)
    nav.plan_step(t_s, sensed, fields, movers)     # with display: live eq. 11 rollouts in nav.local_plan
"""

from __future__ import annotations

from workbench.core.maps.fields import StaticFields
from workbench.core.navigation.supervised import SupervisedNavigator
from workbench.core.planning.local_planner import plan_local
from workbench.core.trajectory import Trajectory
from workbench.core.types import RobotState
from workbench.errors import InputError, PlanningError


class TrackingNavigator(SupervisedNavigator):
    """Planner + supervisor + controller on the supervisor's reference."""

    def _follow(self, reference: Trajectory) -> None:
        if reference is not self.reference:
            self._set_reference(reference)
            self._adopted.append(reference)

    def _plan_locally(self, t_s: float, sensed: RobotState, fields: StaticFields, movers) -> None:
        """Live eq. 11 rollouts around the reference, for the browser only (the supervisor
        runs its own when it reconstructs)."""
        ref = self.reference
        if not (self.display and self.spec.local_reconstruction and ref is not None):
            return
        try:
            self.local_plan = plan_local((sensed.x_m, sensed.y_m, sensed.psi_rad), sensed.v_mps, sensed.w_radps,
                                         fields, self.config, target_xy=None,
                                         reference_xy=ref.xy, reference_psi=ref.psi_rad, movers=movers)
        except (InputError, PlanningError, ValueError):  # display only: no rollouts to show this period
            self.local_plan = None
