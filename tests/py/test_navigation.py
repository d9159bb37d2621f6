"""The navigation Python API (emonav.navigation): robot models, GVO planner, Navigator."""

from __future__ import annotations

import numpy as np
import pytest

import emonav
from emonav.navigation import (
    COMFORT_DISTANCE,
    REACHABILITY_DISTANCE,
    GvoParams,
    GvoPlanner,
    Navigator,
    NavigatorParams,
    Proxemics,
    make_robot,
    robot_names,
    robot_state,
)


@pytest.mark.parametrize("name", ["holonomic", "unicycle", "bicycle"])
def test_every_robot_model_is_built_by_name_and_steps(name: str) -> None:
    assert name in robot_names()
    robot = make_robot(name)
    assert robot.name == name and robot.max_speed == pytest.approx(0.83)
    s = robot_state((0.0, 0.0))
    for _ in range(20):
        s = robot.step(s, robot.track(s, (0.5, 0.0)), 0.1)
    assert s.position[0] > 0.3 and np.isfinite(s.position).all()
    assert robot.distance_to_body(s, (s.position[0], s.position[1])) < 0


def test_robot_limits_are_overridden_and_checked() -> None:
    assert make_robot("holonomic", max_speed=1.2).max_speed == pytest.approx(1.2)
    with pytest.raises(ValueError, match=r"unknown robot 'tank'.*holonomic, unicycle, bicycle"):
        make_robot("tank")
    with pytest.raises(ValueError, match="radius must be > 0, got -1"):
        make_robot("holonomic", radius=-1.0)
    with pytest.raises(ValueError, match="limit max_speed must be finite"):
        make_robot("unicycle", max_speed=float("nan"))
    with pytest.raises(ValueError, match="unknown holonomic limit 'wheels'"):
        make_robot("holonomic", wheels=3.0)


def test_a_car_nose_to_a_wall_backs_out() -> None:
    """The car's nose 0.15 m from a wall, its goal behind it: it cannot turn without touching the
    wall, so with the default reverse (0.3 m/s) it backs towards the goal; without reverse it
    stays put, braking."""
    from emonav.obstacles import ObstacleMap

    wall = ObstacleMap(segments=[[[0.55, -2.0], [0.55, 2.0]]])  # half length 0.4 + 0.15
    for reverse, moved in ((None, True), (0.0, False)):
        car = make_robot("bicycle") if reverse is None else make_robot("bicycle", max_reverse=0.0)
        planner = GvoPlanner(car, obstacles=wall)
        state = robot_state((0.0, 0.0), heading=0.0)
        for _ in range(40):
            plan = planner.plan(state, (-0.83, 0.0), np.zeros((0, planner.steps, 2)), [])
            state = car.step(state, plan.control, 0.1)
        assert plan.feasible is moved
        assert (state.position[0] < -1.0) is moved
        assert state.position[0] < 0.01  # never into the wall


def test_robot_state_checks_shapes_and_finiteness() -> None:
    s = robot_state(np.array([1.0, 2.0]), velocity=[0.1, 0.0], heading=0.5)
    assert s.position == (1.0, 2.0) and s.velocity == (0.1, 0.0) and s.heading == 0.5
    with pytest.raises(ValueError, match=r"position must have shape \(2,\), got \(3,\)"):
        robot_state((1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="velocity is not finite"):
        robot_state((0.0, 0.0), velocity=(np.nan, 0.0))


def test_proxemics_accepts_names_and_rejects_others() -> None:
    assert Proxemics.parse("emotion") is Proxemics.EMOTION
    assert Proxemics.parse("OFF") is Proxemics.OFF
    assert NavigatorParams(proxemics="neutral").proxemics == Proxemics.NEUTRAL
    assert NavigatorParams(proxemics=Proxemics.OFF).proxemics == "off"
    with pytest.raises(ValueError, match="proxemics must be one of 'emotion', 'neutral', 'off'"):
        NavigatorParams(proxemics="polite")


def test_params_are_validated_at_construction() -> None:
    with pytest.raises(ValueError, match="horizon must be > 0, got -1"):
        GvoParams(horizon=-1.0)
    with pytest.raises(ValueError, match="resolution must be an integer"):
        GvoParams(resolution=2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"tem_matrix must be a finite \(3, 3\) matrix"):
        NavigatorParams(tem_matrix=np.eye(2))
    with pytest.raises(ValueError, match="PredictionParams: unknown field 'magic'; known fields"):
        NavigatorParams(prediction={"magic": 1.0})
    with pytest.raises(ValueError, match="GvoParams: unknown field 'horizn'; known fields are"):
        GvoParams(horizn=3.0)
    with pytest.raises(ValueError, match="GvoParams resolution must be an integer, got 1e"):
        GvoParams(resolution=1e30)  # out of int's range: refused, not cast
    with pytest.raises(ValueError, match="GvoParams resume must be True or False, got 1"):
        GvoParams(resume=1)
    with pytest.raises(ValueError, match="gvo must be a GvoParams or a dict of its fields"):
        NavigatorParams(gvo=3)
    with pytest.raises(ValueError, match="slowdown_distance"):
        NavigatorParams(slowdown_distance=0.0)


def _drive_past(
    nav: Navigator, pedestrian: tuple[float, float], goal: tuple[float, float], steps: int = 200
) -> tuple[float, bool]:
    """Drives the navigator's robot from the origin to `goal` past a standing pedestrian;
    returns the smallest margin (pedestrian-centre-to-body distance minus the hard distance the
    navigator kept that cycle) and whether the goal was reached."""
    robot = nav.robot
    nav.set_goal(goal)
    s = robot_state((0.0, 0.0))
    margin = np.inf
    for k in range(steps):
        step = nav.step(0.1 * k, [7], [pedestrian], s)
        if step.at_goal:
            return margin, True
        assert np.isfinite(step.control).all() and not step.braking
        s = robot.step(s, step.control, 0.1)
        margin = min(margin, robot.distance_to_body(s, pedestrian) - step.pedestrians.hard[0])
    return margin, False


@pytest.mark.parametrize("name", ["holonomic", "unicycle"])
def test_robot_passes_a_standing_pedestrian_with_comfort_distance(name: str) -> None:
    nav = Navigator(make_robot(name))
    margin, reached = _drive_past(nav, (4.0, 0.05), (8.0, 0.0))
    assert reached
    assert margin >= -1e-6


def test_a_goal_beside_someone_standing_is_waited_for_not_circled() -> None:
    """Someone stands 0.3 m from the goal for 12 s, then walks away: the robot heads for the
    nearest point outside their comfort disc, waits there (little path, never in the disc),
    and once they have gone reaches the goal."""
    nav = Navigator("holonomic")
    robot = nav.robot
    goal = np.array([6.0, 0.0])
    nav.set_goal(goal, tolerance=0.3)
    s = robot_state((0.0, 0.0))
    path, blocked, reached = 0.0, [], None
    for k in range(300):
        t = 0.1 * k
        person = goal + (0.3, 0.0) if t < 12.0 else goal + (0.3 + 1.2 * (t - 12.0), 3.0)
        step = nav.step(t, [5], [person], s)
        if step.at_goal:
            reached = t
            break
        blocked.append(step.goal_blocked)
        before = np.array(s.position)
        s = robot.step(s, step.control, 0.1)
        path += float(np.linalg.norm(np.array(s.position) - before))
        if t < 12.0:
            assert robot.distance_to_body(s, person) >= step.pedestrians.hard[0] - 1e-6
    assert all(blocked[:100]) and not blocked[-1]
    assert reached is not None and reached > 12.0
    assert path < 6.5  # straight there, no weaving or circling


def test_proxemics_off_keeps_only_the_physical_radius() -> None:
    nav = Navigator("holonomic", params=NavigatorParams(proxemics="off"))
    margin, reached = _drive_past(nav, (4.0, 0.05), (8.0, 0.0))
    # Only the physical 0.25 m is kept: the robot passes closer than any comfort distance. The
    # plan keeps 0.25 m from the forecast, which for someone standing drifts by millimetres (the
    # estimator's velocity is not exactly 0), and the margin here is to where they really stand.
    assert reached and -0.01 <= margin < COMFORT_DISTANCE["happy"] - 0.25


def test_navigator_step_reports_pedestrians_as_arrays() -> None:
    nav = Navigator("holonomic")
    nav.set_goal((6.0, 0.0))
    s = robot_state((0.0, 0.0))
    step = nav.step(0.0, np.array([3, 9]), np.array([[3.0, 1.5], [2.0, -2.0]]), s)
    peds = step.pedestrians
    assert len(peds) == 2 and peds.id.tolist() == [3, 9]
    assert peds.emotion.shape == (2, 3) and peds.velocity.shape == (2, 2)
    # Unconverged and faceless: the cautious label (sad), with its Table III distances.
    assert not peds.converged.any() and peds.label.tolist() == ["sad", "sad"]
    np.testing.assert_allclose(peds.hard, COMFORT_DISTANCE["sad"])
    np.testing.assert_allclose(peds.soft, REACHABILITY_DISTANCE["sad"])
    k = step.plan.trajectory.shape[0]
    assert step.forecast.shape == (2, k, 2) and step.velocity.shape == (2,)
    assert np.linalg.norm(step.velocity) <= nav.robot.max_speed + 1e-9
    # A confident angry face makes pedestrian 3 angry at once.
    step = nav.step(0.1, [3, 9], [[3.0, 1.5], [2.0, -2.0]], s, faces={3: (0.0, 0.9, 0.05)})
    assert step.pedestrians.label[0] == "angry" and bool(step.pedestrians.face[0])
    assert step.pedestrians.hard[0] == pytest.approx(COMFORT_DISTANCE["angry"])
    # An empty frame is fine; no goal means stop.
    assert len(nav.step(0.2, [], np.zeros((0, 2)), s).pedestrians) == 0
    nav.reset()
    assert nav.goal is None and nav.step(0.3, [], [], s).control == (0.0, 0.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.5, [1], [[np.nan, 0.0]]), r"positions\[0\] is not finite"),
        ((0.5, [1, 2], [[1.0, 0.0]]), r"positions must have shape \(2, 2\), got \(1, 2\)"),
        ((0.5, [1, 1], [[1.0, 0.0], [2.0, 0.0]]), "ids has a duplicate: 1"),
        ((0.5, [1.5], [[1.0, 0.0]]), r"ids\[0\] must be a whole number"),
        ((np.inf, [1], [[1.0, 0.0]]), "time must be finite"),
        ((0.0, [1], [[1.0, 0.0]]), "time 0 must be finite and after the last call's 0.1"),
    ],
)
def test_navigator_rejects_bad_frames(args: tuple[object, ...], message: str) -> None:
    nav = Navigator("holonomic")
    nav.set_goal((5.0, 0.0))
    s = robot_state((0.0, 0.0))
    nav.step(0.1, [1], [[1.0, 2.0]], s)
    with pytest.raises(ValueError, match=message):
        nav.step(*args, s)  # type: ignore[arg-type]


def test_navigator_rejects_bad_faces_robot_and_goal() -> None:
    nav = Navigator("holonomic")
    s = robot_state((0.0, 0.0))
    with pytest.raises(ValueError, match=r"faces\[8\]: track 8 is not in ids"):
        nav.step(0.0, [7], [[1.0, 0.0]], s, faces={8: (0.9, 0.0, 0.0)})
    with pytest.raises(ValueError, match=r"faces\[7\] must be \(happy, angry, sad\) in \[0, 1\]"):
        nav.step(0.0, [7], [[1.0, 0.0]], s, faces={7: (1.5, 0.0, 0.0)})
    with pytest.raises(ValueError, match="robot must be a RobotState"):
        nav.step(0.0, [7], [[1.0, 0.0]], (0.0, 0.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="goal is not finite"):
        nav.set_goal((np.nan, 1.0))
    with pytest.raises(ValueError, match="tolerance must be > 0"):
        nav.set_goal((1.0, 1.0), tolerance=0.0)


@pytest.mark.parametrize("name", ["holonomic", "unicycle", "bicycle"])
def test_plan_with_a_pedestrian_exactly_on_the_robot_is_finite_and_within_limits(
    name: str,
) -> None:
    robot = make_robot(name)
    planner = GvoPlanner(robot)
    s = robot_state((1.0, -2.0), velocity=(0.4, 0.0))
    forecast = np.tile([1.0, -2.0], (1, planner.steps, 1))  # standing on the robot's centre
    plan = planner.plan(s, (0.83, 0.0), forecast, hard=COMFORT_DISTANCE["sad"], soft=1.49)
    assert np.isfinite(plan.control).all() and np.isfinite(plan.trajectory).all()
    assert np.isfinite([plan.min_margin, plan.min_pedestrian_distance, plan.cost]).all()
    assert plan.braking and not plan.feasible and plan.binding == "pedestrian"
    after = robot.step(s, plan.control, 0.1)
    speed = float(np.hypot(*after.velocity))
    assert speed <= robot.max_speed + 1e-9
    # Speed changes within the acceleration limit (the steered models also turn the velocity,
    # within their yaw limits, so only the holonomic disc bounds the whole vector change).
    assert abs(speed - 0.4) <= robot.max_accel * 0.1 + 1e-9
    if name == "holonomic":
        dv = np.hypot(after.velocity[0] - 0.4, after.velocity[1])
        assert dv <= robot.max_accel * 0.1 + 1e-9


def test_plan_keeps_the_comfort_distance_when_feasible() -> None:
    planner = GvoPlanner("holonomic")
    s = robot_state((0.0, 0.0), velocity=(0.8, 0.0))
    forecast = np.tile([2.5, 0.0], (1, planner.steps, 1))
    plan = planner.plan(s, (0.83, 0.0), forecast, hard=[1.1271], soft=[1.4897], ids=[42])
    assert plan.feasible and not plan.braking and plan.samples >= plan.feasible_samples > 0
    assert plan.min_pedestrian_distance >= 1.1271 - 1e-9
    assert plan.trajectory.shape == (planner.steps, 2)
    assert plan.binding in ("none", "pedestrian") and plan.binding_id in (-1, 42)


def test_fallback_steps_aside_from_a_faster_walker_rather_than_fleeing() -> None:
    """Someone walks at 1.5 m/s straight at a standing robot whose goal lies the way they walk:
    no control keeps their comfort disc. Fleeing ahead (towards the goal) would keep the worst
    margin large for a second and then be caught; the fallback steps aside, intrudes briefly,
    never touches, and is clear of the disc by the end of the horizon."""
    planner = GvoPlanner("holonomic")
    k = np.arange(1, planner.steps + 1)
    forecast = np.stack([-2.5 + 1.5 * 0.1 * k, np.full(planner.steps, 0.05)], 1)[None]
    plan = planner.plan(
        robot_state((0.0, 0.0)), (0.83, 0.0), forecast, hard=[1.1271], soft=[1.4897], ids=[7]
    )
    assert plan.braking and not plan.feasible and plan.binding == "pedestrian"
    gap = np.linalg.norm(plan.trajectory - forecast[0], axis=1) - 0.3  # to the body
    assert plan.min_pedestrian_distance > 0.3  # no contact (contact_distance)
    assert gap[-1] >= 1.1271  # out of the disc at the end
    assert plan.trajectory[-1, 1] < -1.0  # aside, away from the side they walk on


def _walk_with_a_group(params: GvoParams) -> tuple[np.ndarray, float]:
    """Closed loop, 10 s: four people abreast (0.8 m apart, comfort 0.92 m) walk at 1.0 m/s
    straight at the robot, whose goal lies behind them; forecasts are exact (constant velocity).
    Returns the robot's positions (after each 0.1 s cycle) and the smallest distance from a
    group member's centre to the robot's body over the walk."""
    planner = GvoPlanner("holonomic", params=params)
    robot = make_robot("holonomic")
    steps = planner.steps
    lateral = np.array([-1.2, -0.4, 0.4, 1.2])
    state = robot_state((0.0, 0.0))
    path = []
    for c in range(100):
        t = 0.1 * c
        k = t + 0.1 * np.arange(1, steps + 1)
        ahead = np.stack(np.broadcast_arrays(lateral[:, None], 5.0 - k[None]), 2)
        plan = planner.plan(state, (0.0, 0.83), ahead, hard=0.9203, soft=1.3609)
        state = robot.step(state, plan.control, 0.1)
        path.append(state.position)
    p = np.array(path)
    now = np.stack(np.broadcast_arrays(lateral[None], 4.9 - 0.1 * np.arange(100)[:, None]), 2)
    return p, float((np.linalg.norm(now - p[:, None], axis=2) - 0.3).min())


def test_a_group_walking_at_the_robot_is_let_past_not_fled_from() -> None:
    """A group wider and faster than the robot can outrun: within the horizon fleeing ahead
    keeps every disc for a while, so a planner blind past its horizon and free to back away
    flees (metres backwards, every cycle deferring the intrusion). The retreat constraint
    (default) and the extrapolation beyond the horizon (default) each stop that: the robot steps
    aside, never backs away, is never in a comfort disc, and is past them by the end."""
    fled, _ = _walk_with_a_group(GvoParams(extrapolation=0.0, limit_retreat=False))
    assert fled[:, 1].min() < -3.0  # ran before them for metres
    for params in (GvoParams(), GvoParams(extrapolation=0.0), GvoParams(limit_retreat=False)):
        aside, closest = _walk_with_a_group(params)
        assert closest >= 0.9203
        if params.limit_retreat:
            assert np.diff(aside[:, 1]).min() >= -1e-9  # never a step backwards
        else:
            assert aside[:, 1].min() > -1.5
        assert abs(aside[:, 0]).max() > 1.6  # out to the side of the group (edge discs at ±2.1)
        assert aside[-1, 1] > 2.0  # and on towards the goal once they passed


def test_plan_rejects_bad_input_naming_it() -> None:
    planner = GvoPlanner("holonomic")
    s = robot_state((0.0, 0.0))
    k = planner.steps
    good = np.zeros((1, k, 2)) + 3.0
    with pytest.raises(
        ValueError, match=rf"forecast must have shape \(N, {k}, 2\), got \(1, 5, 2\)"
    ):
        planner.plan(s, (0.8, 0.0), np.zeros((1, 5, 2)), 0.9)
    bad = good.copy()
    bad[0, 3, 1] = np.nan
    with pytest.raises(ValueError, match=r"forecast\[0\] is not finite"):
        planner.plan(s, (0.8, 0.0), bad, 0.9)
    with pytest.raises(ValueError, match=r"hard\[0\] must be >= 0, got -0.5"):
        planner.plan(s, (0.8, 0.0), good, [-0.5])
    with pytest.raises(ValueError, match=r"soft must be a scalar or have shape \(1,\)"):
        planner.plan(s, (0.8, 0.0), good, 0.9, [1.0, 2.0])
    with pytest.raises(ValueError, match="preferred_velocity is not finite"):
        planner.plan(s, (np.inf, 0.0), good, 0.9)
    # No pedestrians at all: straight at the preferred velocity.
    plan = planner.plan(s, (0.5, 0.0), np.zeros((0, k, 2)), [])
    assert plan.feasible and plan.control == pytest.approx((0.5, 0.0))


def test_navigator_plans_with_a_forecast_of_your_own() -> None:
    """A forecast given to step() replaces the predictor's: someone standing 5 m away whom the
    caller's predictor sends across the robot's way is kept at their comfort distance; a
    forecast of the wrong shape is refused, naming it."""
    nav = Navigator("holonomic")
    nav.set_goal((6.0, 0.0))
    assert nav.forecast_steps == 30  # 3 s at 0.1 s
    k = np.arange(1, 31)
    crossing = np.stack([np.full(30, 2.0), 3.0 - 0.2 * k], 1)[None]
    step = nav.step(0.0, [9], [(2.0, 5.0)], robot_state((0.0, 0.0)), forecast=crossing)
    assert np.allclose(step.forecast, crossing)
    assert 1.1271 - 1e-9 <= step.plan.min_pedestrian_distance < 2.0
    with pytest.raises(ValueError, match=r"forecast must have shape \(1, K, 2\), got \(2, 30, 2\)"):
        nav.step(0.1, [9], [(2.0, 5.0)], robot_state((0.0, 0.0)), forecast=np.zeros((2, 30, 2)))
    with pytest.raises(ValueError, match=r"must have dt 0\.1 and 30 steps"):
        nav.step(0.1, [9], [(2.0, 5.0)], robot_state((0.0, 0.0)), forecast=np.zeros((1, 5, 2)))


def test_cautious_planning_also_avoids_where_constant_velocity_leads() -> None:
    """Someone walks south at 1 m/s towards the robot's way while the forecast says they stand
    still: planned on the forecast alone the robot's plan runs into their path; with
    constant_velocity_hypothesis it keeps their comfort distance from that path too."""
    margins = {}
    for cautious in (False, True):
        nav = Navigator("holonomic", params=NavigatorParams(constant_velocity_hypothesis=cautious))
        nav.set_goal((6.0, 0.0))
        k = nav.forecast_steps
        for t in (0.0, 0.4):  # two estimator frames: 0.4 m south in 0.4 s
            now = np.array([[2.0, 2.4 - t]])
            step = nav.step(
                t, [4], now, robot_state((0.0, 0.0)), forecast=np.repeat(now[:, None], k, 1)
            )
        walking = now[0] + np.outer(0.1 * np.arange(1, k + 1), (0.0, -1.0))
        margins[cautious] = (
            np.linalg.norm(step.plan.trajectory - walking, axis=1).min() - 0.3
        ) - step.pedestrians.hard[0]
    assert margins[False] < -0.5 and margins[True] >= -1e-6


def test_package_exports_the_navigation_api() -> None:
    for name in ("Navigator", "NavigatorParams", "GvoPlanner", "GvoParams", "make_robot"):
        assert name in emonav.__all__ and getattr(emonav, name) is not None
    assert emonav.Proxemics.parse("off") is emonav.Proxemics.OFF


def test_params_classes_are_their_parameter_tables() -> None:
    """The Params classes are the C++ structs, their fields from the parameter table: defaults,
    docs, replace(), equality, hashing and pickling behave like frozen dataclasses."""
    import pickle

    from emonav import _core
    from emonav.navigation import GvoParams, NavigatorParams

    assert GvoParams is _core.GvoParams
    names = [name for name, _, _, _ in GvoParams.fields()]
    assert names[:3] == ["horizon", "dt", "control_dt"] and "reach_weight" in names
    assert all(doc for _, _, _, doc in GvoParams.fields())
    assert dict(GvoParams().to_dict()) == {name: d for name, _, d, _ in GvoParams.fields()}
    assert "reach_weight : float = 1.5" in (GvoParams.__doc__ or "")
    p = GvoParams(horizon=4.0)
    q = p.replace(hold=1.0)
    assert (p.horizon, p.hold, q.horizon, q.hold) == (4.0, 1.5, 4.0, 1.0)
    assert p == GvoParams(horizon=4.0) != q and hash(p) == hash(GvoParams(horizon=4.0))
    with pytest.raises(AttributeError):
        p.horizon = 5.0  # type: ignore[misc]
    # The navigator's estimator is C++'s navigator_enkf_params(), not EnkfParams' defaults.
    nav = NavigatorParams(unconverged="neutral", comfort_margin=0.1, gvo={"reach_weight": 1.0})
    assert nav.enkf.pref_speed_noise_ratio == 1.0 != _core.EnkfParams().pref_speed_noise_ratio
    assert (nav.unconverged, nav.comfort_margin, nav.gvo.reach_weight) == ("neutral", 0.1, 1.0)
    assert pickle.loads(pickle.dumps(nav)) == nav
    assert nav.replace(proxemics="off").proxemics == "off" and nav.proxemics == "emotion"
    with pytest.raises(ValueError, match="unconverged must be one of happy, angry, sad, neutral"):
        NavigatorParams(unconverged="bored")


def test_the_car_reports_the_turning_circles_it_drives() -> None:
    """turning_circles from Python: the car at full lock stays on the reported circle; the
    models that turn on the spot report radius 0."""
    from emonav.navigation import make_robot, robot_state

    car = make_robot("bicycle")
    s = robot_state((1.0, 2.0), heading=np.pi / 2)
    for _ in range(10):  # reach full lock and speed
        s = car.step(s, (0.5, 0.6), 0.1)
    left, right, radius = car.turning_circles(s)
    assert radius == pytest.approx(0.7724, abs=1e-4)
    for centre in (left, right):  # each a quarter turn from its turn's velocity (slip), at r
        assert np.hypot(*(np.array(centre) - np.array(s.position))) == pytest.approx(radius)
    heading = np.array([np.cos(s.heading), np.sin(s.heading)])
    rel = np.array(left) - np.array(s.position)
    assert heading[0] * rel[1] - heading[1] * rel[0] > 0  # the left centre is on the left
    for _ in range(40):
        s = car.step(s, (0.5, 0.6), 0.1)
        assert np.hypot(*(np.array(s.position) - left)) == pytest.approx(radius, abs=2e-3)
    for name in ("holonomic", "unicycle"):
        assert make_robot(name).turning_circles(s)[2] == 0.0


def test_the_look_ahead_reports_its_path_and_takes_the_way_round_someone_standing() -> None:
    """With look_ahead on, each step carries the search's path (from path_time, every
    search.dt); someone standing on the straight line makes the route's way dearer than the way
    round, so the robot follows the path and never enters the comfort disc."""
    from emonav.navigation import SpaceTimeParams

    params = NavigatorParams(look_ahead=True, proxemics="neutral", search={"horizon": 6.0})
    assert isinstance(params.search, SpaceTimeParams) and params.search.horizon == 6.0
    nav = Navigator("holonomic", params=params)
    robot = nav.robot
    nav.set_goal((8.0, 0.0), tolerance=0.3)
    s = robot_state((0.0, 0.0))
    followed, closest = False, np.inf
    for k in range(200):
        step = nav.step(0.1 * k, [3], [(4.0, 0.0)], s)
        if step.at_goal:
            break
        assert step.path.shape[1] == 2 and 1 <= len(step.path) <= round(6.0 / 0.4) + 1
        assert step.path_time <= 0.1 * k and np.isfinite(step.path_cost)
        followed = followed or step.following
        s = robot.step(s, step.control, 0.1)
        closest = min(closest, robot.distance_to_body(s, (4.0, 0.0)))
    assert step.at_goal and followed
    assert closest >= COMFORT_DISTANCE["neutral"] - 0.05
    # Off (the default): no path.
    off = Navigator("holonomic").step(0.0, [3], [(4.0, 0.0)], robot_state((0.0, 0.0)))
    assert off.path.shape == (0, 2) and not off.following


def test_caution_is_checked_and_scales_the_distances_kept() -> None:
    with pytest.raises(ValueError, match=r"navigator caution must be in \[0, 1\], got 1.5"):
        NavigatorParams(caution=1.5)
    with pytest.raises(ValueError, match=r"space-time beam must be in \[1, 100000\], got 0"):
        NavigatorParams(search={"beam": 0})
    hard = []
    for caution in (0.0, 0.5, 1.0):
        nav = Navigator("holonomic", params=NavigatorParams(proxemics="neutral", caution=caution))
        nav.set_goal((8.0, 0.0))
        hard.append(nav.step(0.0, [1], [(3.0, 2.0)], robot_state((0.0, 0.0))).pedestrians.hard[0])
    full = COMFORT_DISTANCE["neutral"]
    assert hard == pytest.approx([0.25, 0.25 + 0.5 * (full - 0.25), full])
