"""The paper's experiments on the humanoid, and synthetic demonstration suites.

- :mod:`.tasks`, :mod:`.tracking`: the figure-8 and whole-body tasks and the Cartesian
  tracking error, shared by both sections;
- :mod:`.inverse_dynamics`: section 3.1 (Figure 2), on-line learning of the torques (its
  public names, over :mod:`.id_trajectory`, :mod:`.id_learner`, :mod:`.id_loop`,
  :mod:`.id_curve`, :mod:`.id_experiment`, :mod:`.id_presets`);
- :mod:`.inverse_kinematics`: section 3.2 (Figure 3), learning the inverse kinematics
  within the receptive fields of the forward model (over :mod:`.ik_arm`,
  :mod:`.ik_learner`, :mod:`.ik_training`, :mod:`.ik_tracking`, :mod:`.ik_experiments`,
  :mod:`.ik_posture`);
- :mod:`.synthetic`: the demonstration suites of ``benchmarks/primitive.py``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dmp_lwppr._compat import lazy_exports

_EXPORTS = {
    "Figure8Task": ".tasks",
    "WholeBodyTask": ".tasks",
    "OnlineInverseDynamics": ".id_learner",
    "humanoid_experiment": ".id_presets",
    "whole_body_experiment": ".id_presets",
    "LearnedInverseKinematics": ".ik_learner",
    "figure3_experiment": ".ik_experiments",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

if TYPE_CHECKING:  # pragma: no cover
    from .id_learner import OnlineInverseDynamics
    from .id_presets import humanoid_experiment, whole_body_experiment
    from .ik_experiments import figure3_experiment
    from .ik_learner import LearnedInverseKinematics
    from .tasks import Figure8Task, WholeBodyTask
