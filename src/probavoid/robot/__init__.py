"""Robot motion models and the one tracking law.

- :mod:`probavoid.robot.kinematics` — the exact motion over a step as pure functions
  (straight, arc, rotate-then-move) and :func:`wrap_angle`;
- :mod:`probavoid.robot.models` — :class:`Holonomic`, :class:`Unicycle`, :class:`DiffDrive`,
  :class:`CrowdNavUnicycle` behind one :class:`RobotModel` interface (``clip``, ``step``,
  ``advance``, ``positions``, ``rollout``, ``control_set``, ``track``), the registry
  :func:`make_robot_model` with :func:`default_limits`, :func:`chord_samples` and
  :func:`limits_report`;
- :mod:`probavoid.robot.tracking` — the tracking law that turns a planner's desired next
  position into a command within the limits.

State ``(..., 5) = [x, y, theta, v, omega]``; commands ``(..., 2)``; every function is
vectorised over the leading batch dimensions.
"""

from probavoid.robot.kinematics import wrap_angle
from probavoid.robot.models import (
    DEFAULT_TRACK_WIDTH,
    DEFAULT_W_MAX,
    ROBOT_MODELS,
    STATE_SIZE,
    CrowdNavUnicycle,
    DiffDrive,
    Holonomic,
    LimitsReport,
    RobotModel,
    Unicycle,
    chord_samples,
    chord_samples_each,
    default_limits,
    limits_report,
    make_robot_model,
    robot_model_limits,
    robot_state,
)

__all__ = [
    "DEFAULT_TRACK_WIDTH",
    "DEFAULT_W_MAX",
    "ROBOT_MODELS",
    "STATE_SIZE",
    "CrowdNavUnicycle",
    "DiffDrive",
    "Holonomic",
    "LimitsReport",
    "RobotModel",
    "Unicycle",
    "chord_samples",
    "chord_samples_each",
    "default_limits",
    "limits_report",
    "make_robot_model",
    "robot_model_limits",
    "robot_state",
    "wrap_angle",
]
