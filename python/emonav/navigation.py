"""Robot navigation among pedestrians (C++ `robot.hpp`, `gvo.hpp`, `navigator.hpp`).

Three levels, each usable alone:

- :func:`make_robot` — a robot model (``"holonomic"``, ``"unicycle"``, ``"bicycle"``) with its
  limits, which integrates one control period (``model.step(state, control, dt)``);
- :class:`GvoPlanner` — one planning cycle of the proxemic GVO planner on a forecast you give it;
- :class:`Navigator` — the whole pipeline (EnKF-EM estimation, TEM and faces → emotion label →
  comfort and reachability distances, prediction, GVO) behind one ``step`` per control cycle.

A control is two numbers whose meaning depends on the model: holonomic — the commanded
world-frame velocity (vx, vy) [m/s]; unicycle — forward speed v [m/s] and yaw rate ω [rad/s];
bicycle — forward speed v [m/s] and steering angle δ [rad]. Units are SI, positions in the world
frame on the ground plane. Bad input raises ValueError naming the argument; the planner never
returns NaN.

>>> import numpy as np
>>> from emonav.navigation import Navigator, make_robot, robot_state
>>> robot = make_robot("holonomic")
>>> nav = Navigator(robot)
>>> nav.set_goal((6.0, 0.0))
>>> state = robot_state((0.0, 0.0))
>>> step = nav.step(0.0, [7], [[3.0, 0.0]], state)   # one pedestrian standing at (3, 0)
>>> state = robot.step(state, step.control, 0.1)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from enum import Enum
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray, IntArray, as_float_array, as_ids, as_points, per_agent
from emonav.obstacles import ObstacleMap

RobotModel = _core.RobotModel
"""A robot model from :func:`make_robot`: ``name``, ``max_speed`` [m/s], ``max_accel`` [m/s²],
``bounding_radius`` [m], ``step(state, control, dt) -> RobotState``, ``track(state,
desired_velocity) -> control``, ``distance_to_body(state, point) -> float`` [m, signed],
``turning_circles(state) -> ((x, y) left centre, (x, y) right centre, radius)`` of the tightest
turns [m] (radius 0 for the models that turn on the spot)."""

RobotState = _core.RobotState
"""A robot's state: ``position``, ``velocity`` (world frame), ``heading`` [rad] and ``turn``
(unicycle: yaw rate [rad/s]; bicycle: steering angle [rad]). Build one with :func:`robot_state`."""


#: Comfort distance cd_e per emotion label (hard constraint) [m], IROS paper Table III.
COMFORT_DISTANCE: Mapping[str, float] = {
    "happy": 0.9004,
    "sad": 1.1271,
    "angry": 0.9975,
    "neutral": 0.9203,
}
#: Reachability distance rd_e per emotion label (soft cost) [m], IROS paper Table III.
REACHABILITY_DISTANCE: Mapping[str, float] = {
    "happy": 1.2738,
    "sad": 1.4897,
    "angry": 1.3838,
    "neutral": 1.3609,
}


def robot_names() -> list[str]:
    """The robot models :func:`make_robot` knows."""
    return list(_core.robot_names())


def make_robot(name: str, **limits: float) -> RobotModel:
    """A robot model by name, with default limits unless overridden.

    holonomic : radius [m], max_speed [m/s], max_accel [m/s²] (defaults Pepper-like: 0.3, 0.83,
    1.0). unicycle : radius, max_speed, max_reverse, max_accel, max_yaw_rate [rad/s],
    max_yaw_accel [rad/s²]. bicycle : length, width, wheelbase [m], max_speed, max_reverse,
    max_accel, max_steer [rad], max_steer_rate [rad/s]. Unknown names, unknown limits and bad
    values raise ValueError.
    """
    known = robot_names()
    if not isinstance(name, str) or name not in known:
        raise ValueError(f"unknown robot {name!r}: known robots are {', '.join(known)}")
    checked: dict[str, float] = {}
    for key, value in limits.items():
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
            raise ValueError(f"limit {key} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"limit {key} must be finite, got {value}")
        checked[key] = float(value)
    return _core.make_robot(name, checked)


def _pair(value: Any, name: str) -> tuple[float, float]:
    arr = as_float_array(value, name)
    if arr.shape != (2,):
        raise ValueError(f"{name} must have shape (2,), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} is not finite: {arr.tolist()}")
    return float(arr[0]), float(arr[1])


def _scalar(value: Any, name: str) -> float:
    arr = as_float_array(value, name)
    if arr.shape != ():
        raise ValueError(f"{name} must be a scalar, got shape {arr.shape}")
    if not np.isfinite(arr):
        raise ValueError(f"{name} must be finite, got {float(arr)}")
    return float(arr)


def robot_state(
    position: Any, velocity: Any = (0.0, 0.0), heading: float = 0.0, turn: float = 0.0
) -> RobotState:
    """A :data:`RobotState` from array-likes: position (2,) [m], velocity (2,) [m/s], world
    frame; heading [rad]; turn (unicycle yaw rate [rad/s], bicycle steering angle [rad])."""
    return _core.RobotState(
        _pair(position, "position"),
        _pair(velocity, "velocity"),
        _scalar(heading, "heading"),
        _scalar(turn, "turn"),
    )


def _robot(robot: RobotModel | str) -> RobotModel:
    if isinstance(robot, str):
        return make_robot(robot)
    if not isinstance(robot, _core.RobotModel):
        raise ValueError(f"robot must be a name or a model from make_robot, got {robot!r}")
    return robot


def _check_state(state: Any, name: str = "robot") -> RobotState:
    if not isinstance(state, _core.RobotState):
        raise ValueError(f"{name} must be a RobotState (see robot_state), got {state!r}")
    return state


class Proxemics(str, Enum):
    """Which distances the planner keeps from each pedestrian: ``"emotion"`` — comfort (hard)
    and reachability (soft) from the pedestrian's emotion label (Table III); ``"neutral"`` — the
    neutral row for everyone; ``"off"`` — the physical radius, no soft cost (plain GVO)."""

    EMOTION = "emotion"
    NEUTRAL = "neutral"
    OFF = "off"

    @classmethod
    def parse(cls, value: Proxemics | str | _core.Proxemics) -> Proxemics:
        """A Proxemics from itself, its name (any case) or the C++ enum."""
        if isinstance(value, _core.Proxemics):
            return cls(value.name.lower())
        if isinstance(value, str):
            try:
                return cls(value.lower())
            except ValueError:
                pass
        names = ", ".join(repr(p.value) for p in cls)
        raise ValueError(f"proxemics must be one of {names}, got {value!r}")

    def to_core(self) -> _core.Proxemics:
        return getattr(_core.Proxemics, self.name)  # type: ignore[no-any-return]


GvoParams = _core.GvoParams
"""GVO planner parameters: the C++ struct (gvo.hpp), its fields made from its parameter table
(``GvoParams.fields()``; docs/parameters.md). ``GvoParams(horizon=4.0)``, ``p.replace(hold=1.0)``;
a bad value raises ValueError naming the field."""

SpaceTimeParams = _core.SpaceTimeParams
"""The look-ahead's space-time search (spacetime.hpp): the C++ struct, its fields made from its
parameter table (``SpaceTimeParams.fields()``; docs/parameters.md)."""

NavigatorParams = _core.NavigatorParams
"""Navigator parameters: the C++ struct (navigator.hpp) with its nested ``enkf``
(:class:`emonav.enkf.EnkfParams`), ``prediction`` (:class:`emonav.prediction.PredictionParams`),
``gvo`` (:class:`GvoParams`) and ``search`` (:class:`SpaceTimeParams`), each given as an instance
or a dict of the fields to change;
``proxemics`` and ``unconverged`` by name. Fields from its parameter table
(``NavigatorParams.fields()``; docs/parameters.md)."""


PlanResult = _core.PlanResult
"""One planning cycle's outcome: the C++ struct (gvo.hpp); see its docstring for the fields."""


class GvoPlanner:
    """The proxemic GVO planner: one call plans one control cycle.

    Parameters
    ----------
    robot : a model from :func:`make_robot`, or its name
    params : :class:`GvoParams`
    obstacles : static obstacles, kept ``params.obstacle_margin`` away
    """

    def __init__(
        self,
        robot: RobotModel | str = "holonomic",
        *,
        params: GvoParams | None = None,
        obstacles: ObstacleMap | None = None,
    ) -> None:
        self._robot = _robot(robot)
        self._params = params if params is not None else GvoParams()
        if obstacles is not None and not isinstance(obstacles, ObstacleMap):
            raise ValueError(f"obstacles must be an ObstacleMap, got {obstacles!r}")
        if not isinstance(self._params, GvoParams):
            raise ValueError(f"params must be a GvoParams, got {self._params!r}")
        if obstacles is None:
            self._impl = _core.GvoPlanner(self._robot, self._params)
        else:
            self._impl = _core.GvoPlanner(self._robot, self._params, obstacles._impl)

    @property
    def robot(self) -> RobotModel:
        return self._robot

    @property
    def params(self) -> GvoParams:
        return self._params

    @property
    def steps(self) -> int:
        """K, the steps of every forecast row: round(horizon / dt)."""
        return int(self._impl.steps)

    def plan(
        self,
        robot: RobotState,
        preferred_velocity: Any,
        forecast: Any,
        hard: Any,
        soft: Any = 0.0,
        *,
        ids: Any = None,
        previous_control: Any = (0.0, 0.0),
    ) -> PlanResult:
        """Plans one cycle.

        robot : the robot's state now; preferred_velocity : (2,) [m/s], world frame; forecast :
        (N, K, 2) each pedestrian's predicted centre at steps k = 1…K [m]; hard : (N,) or scalar,
        the distance the body must keep from each centre [m] (comfort cd_e, or the physical
        radius); soft : (N,) or scalar, reachability distance rd_e [m] (0: no cost); ids : (N,)
        int, reported as ``binding_id``; previous_control : the last command (smoothness term).
        """
        state = _check_state(robot)
        pref = _pair(preferred_velocity, "preferred_velocity")
        k = self.steps
        f = as_float_array(forecast, "forecast")
        if f.size == 0:
            f = f.reshape(0, k, 2)
        if f.ndim != 3 or f.shape[1:] != (k, 2):
            raise ValueError(f"forecast must have shape (N, {k}, 2), got {f.shape}")
        bad = ~np.isfinite(f).all(axis=(1, 2))
        if bad.any():
            raise ValueError(f"forecast[{int(np.flatnonzero(bad)[0])}] is not finite")
        n = f.shape[0]
        h = _distances(hard, "hard", n)
        s = _distances(soft, "soft", n)
        id_list = None if ids is None else _ids(ids, n).tolist()
        prev = _pair(previous_control, "previous_control")
        result = self._impl.plan(
            state, pref, np.ascontiguousarray(f), h, s, ids=id_list, previous_control=prev
        )
        return result


def _distances(value: Any, name: str, n: int) -> FloatArray:
    arr = per_agent(value, name, n)
    if (arr < 0).any():
        i = int(np.flatnonzero(arr < 0)[0])
        raise ValueError(f"{name}[{i}] must be >= 0, got {arr[i]}")
    return arr


def _ids(value: Any, n: int | None = None) -> IntArray:
    return as_ids(value, "ids", n)


def _frame(ids: Any, positions: Any) -> tuple[IntArray, FloatArray]:
    i = _ids(ids)
    p = as_float_array(positions, "positions")
    if p.size == 0 and len(i) == 0:
        p = p.reshape(0, 2)
    return i, as_points(p, "positions", len(i))


Pedestrians = _core.Pedestrians
"""What the navigator made of each pedestrian this cycle: columns (numpy arrays) built in C++,
one row per input track; see its docstring for the fields."""

NavigatorStep = _core.NavigatorStep
"""One control cycle's command and what it was based on (navigator.hpp, NavigatorCommand); see
its docstring for the fields."""


class Navigator:
    """The embedded control loop's whole API: estimation, emotion, proxemics, prediction and
    GVO behind one :meth:`step` per control cycle.

    Parameters
    ----------
    robot : a model from :func:`make_robot`, or its name
    params : :class:`NavigatorParams`
    obstacles : static obstacles; the preferred velocity goes round them along a grid path

    Feed it every tracker frame (``step`` while driving, ``observe`` before setting off); the
    estimator needs a few frames per pedestrian before their emotion counts — until then, and
    without a face, a pedestrian is neutral. Without a goal the command is stop.
    """

    def __init__(
        self,
        robot: RobotModel | str = "holonomic",
        *,
        params: NavigatorParams | None = None,
        obstacles: ObstacleMap | None = None,
    ) -> None:
        self._robot = _robot(robot)
        self._params = params if params is not None else NavigatorParams()
        if not isinstance(self._params, NavigatorParams):
            raise ValueError(f"params must be a NavigatorParams, got {self._params!r}")
        if obstacles is not None and not isinstance(obstacles, ObstacleMap):
            raise ValueError(f"obstacles must be an ObstacleMap, got {obstacles!r}")
        if obstacles is None:
            self._impl = _core.Navigator(self._robot, self._params)
        else:
            self._impl = _core.Navigator(self._robot, self._params, obstacles._impl)
        self._goal: tuple[float, float] | None = None

    @property
    def robot(self) -> RobotModel:
        return self._robot

    @property
    def params(self) -> NavigatorParams:
        return self._params

    @property
    def goal(self) -> tuple[float, float] | None:
        """The goal [m], or None."""
        return self._goal

    @property
    def forecast_steps(self) -> int:
        """K of a forecast given to :meth:`step`: one position every params.gvo.dt seconds."""
        return int(self._impl.forecast_steps)

    def set_goal(self, goal: Any, *, tolerance: float = 0.3) -> None:
        """Sets the goal (2,) [m] and the distance within which it counts as reached [m, > 0]."""
        g = _pair(goal, "goal")
        tol = _scalar(tolerance, "tolerance")
        if tol <= 0:
            raise ValueError(f"tolerance must be > 0, got {tol}")
        self._impl.set_goal(g, tol)
        self._goal = g

    def observe(self, time: float, ids: Any, positions: Any) -> None:
        """Only feeds the estimator and the movement patterns with one tracker frame: ids (N,)
        int, positions (N, 2) [m] at `time` [s] (e.g. the frames before the robot sets off)."""
        i, p = _frame(ids, positions)
        self._impl.observe(_scalar(time, "time"), i, p)

    def step(
        self,
        time: float,
        ids: Any,
        positions: Any,
        robot: RobotState,
        faces: Mapping[int, Any] | None = None,
        forecast: Any = None,
    ) -> NavigatorStep:
        """One control cycle at `time` [s] (after the previous call's).

        ids : (N,) int, the tracks' ids (no duplicates); positions : (N, 2) [m], world frame;
        robot : the robot's state now; faces : optional {id: E_f = (happy, angry, sad)}, each in
        [0, 1], for tracks whose face the robot's camera sees (emonav.face.associate);
        forecast : optional (N, K, 2) predicted positions [m] in the order of `ids`, at the
        planner's steps (K = :attr:`forecast_steps`, every params.gvo.dt seconds from `time`):
        the plan uses them instead of emonav's predictor (a predictor of your own); estimation,
        emotion and distances are unchanged.
        Raises ValueError, changing nothing, on bad input.
        """
        t = _scalar(time, "time")
        i, p = _frame(ids, positions)
        state = _check_state(robot)
        face_map: dict[Any, tuple[float, float, float]] = {}  # the stub's key type is invariant
        known = set(i.tolist())
        for key, value in (faces or {}).items():
            if isinstance(key, bool) or not isinstance(key, int | np.integer):
                raise ValueError(f"faces keys must be track ids (int), got {key!r}")
            if int(key) not in known:
                raise ValueError(f"faces[{key}]: track {key} is not in ids")
            e = as_float_array(value, f"faces[{key}]")
            if e.shape != (3,) or not np.isfinite(e).all() or (e < 0).any() or (e > 1).any():
                raise ValueError(
                    f"faces[{key}] must be (happy, angry, sad) in [0, 1], got {e.tolist()}"
                )
            face_map[int(key)] = (float(e[0]), float(e[1]), float(e[2]))
        f = None
        if forecast is not None:
            f = as_float_array(forecast, "forecast")
            if f.ndim != 3 or f.shape[0] != len(i) or f.shape[2] != 2:
                raise ValueError(f"forecast must have shape ({len(i)}, K, 2), got {f.shape}")
            f = np.ascontiguousarray(f)
        return self._impl.step(t, i, p, state, face_map, f)

    def reset(self) -> None:
        """Forgets every pedestrian, the movement patterns and the goal."""
        self._impl.reset()
        self._goal = None


__all__ = [
    "COMFORT_DISTANCE",
    "REACHABILITY_DISTANCE",
    "GvoParams",
    "GvoPlanner",
    "Navigator",
    "NavigatorParams",
    "NavigatorStep",
    "Pedestrians",
    "PlanResult",
    "Proxemics",
    "RobotModel",
    "RobotState",
    "SpaceTimeParams",
    "make_robot",
    "robot_names",
    "robot_state",
]
