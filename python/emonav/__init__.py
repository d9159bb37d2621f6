"""emonav: emotion-aware social robot navigation.

The C++ core (ORCA crowd model, EnKF-EM estimator, prediction, the GVO planner and the
Navigator that composes them, see :mod:`emonav.navigation`) is reached through small Python
classes that work on whole NumPy arrays:

>>> import numpy as np, emonav
>>> crowd = emonav.Crowd(np.array([[-5.0, 0.01], [5.0, -0.01]]))
>>> crowd.steer_towards(np.array([[5.0, 0.0], [-5.0, 0.0]]), speed=1.3)
>>> crowd.step(10)

Units are SI and positions are in one world frame on the ground plane.
"""

from __future__ import annotations

try:
    from emonav import _core
except ImportError as exc:  # pragma: no cover - only when the package was not built
    raise ImportError(
        "emonav's C++ core (emonav._core) is not built or does not import: run `make setup` "
        f"in the emonav checkout, or `pip install .` ({exc})"
    ) from exc

from emonav.navigation import (
    GvoParams,
    GvoPlanner,
    Navigator,
    NavigatorParams,
    NavigatorStep,
    PlanResult,
    Proxemics,
    RobotState,
    SpaceTimeParams,
    make_robot,
    robot_state,
)
from emonav.obstacles import ObstacleMap
from emonav.orca import AgentParams, Crowd, OrcaResult, orca_velocity
from emonav.prediction import Prediction, PredictionParams, Predictor

__version__: str = _core.__version__

__all__ = [
    "AgentParams",
    "Crowd",
    "GvoParams",
    "GvoPlanner",
    "Navigator",
    "NavigatorParams",
    "NavigatorStep",
    "ObstacleMap",
    "OrcaResult",
    "PlanResult",
    "Prediction",
    "PredictionParams",
    "Predictor",
    "Proxemics",
    "RobotState",
    "SpaceTimeParams",
    "__version__",
    "make_robot",
    "orca_velocity",
    "robot_state",
]
