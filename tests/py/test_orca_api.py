"""The Python ORCA API: whole-array calls, exact behaviour, and clear errors on bad input."""

from __future__ import annotations

import numpy as np
import pytest

import emonav
from emonav.orca import preferred_velocities_towards


def test_head_on_pair_passes_point_symmetrically() -> None:
    crowd = emonav.Crowd(np.array([[-5.0, 0.01], [5.0, -0.01]]))
    goals = np.array([[5.0, 0.01], [-5.0, -0.01]])
    traj = crowd.simulate(300, goals, 1.0, arrival_radius=1e-6)
    np.testing.assert_allclose(traj[:, 0], -traj[:, 1], atol=1e-12)
    gap = np.linalg.norm(traj[:, 0] - traj[:, 1], axis=1)
    assert gap.min() >= 0.6 - 1e-9
    assert np.abs(traj[:, 0, 1]).max() > 0.2  # stepped aside
    np.testing.assert_allclose(traj[-1], goals, atol=1e-6)


def test_single_agent_query_matches_the_crowd_step() -> None:
    rng = np.random.default_rng(4)
    pos = rng.uniform(-3, 3, (12, 2))
    vel = rng.uniform(-0.5, 0.5, (12, 2))
    pref = rng.uniform(-1.2, 1.2, (12, 2))
    walls = emonav.ObstacleMap(segments=[[[-4.0, 3.5], [4.0, 3.5]]])
    crowd = emonav.Crowd(
        pos, velocities=vel, preferred_velocities=pref, obstacles=walls, max_neighbors=5
    )
    crowd.step()
    params = crowd.agent_params(0)
    for i in range(12):
        others = np.arange(12) != i
        r = emonav.orca_velocity(
            pos[i],
            vel[i],
            pref[i],
            params=params,
            neighbor_positions=pos[others],
            neighbor_velocities=vel[others],
            obstacles=walls,
        )
        np.testing.assert_array_equal(r.velocity, crowd.velocities[i])
        assert r.feasible == crowd.feasible[i]
        assert r.num_agent_lines <= 5


def test_alone_an_agent_walks_its_preferred_velocity_capped_at_max_speed() -> None:
    r = emonav.orca_velocity([0, 0], [0, 0], [0.6, 0.8], params=emonav.AgentParams(max_speed=1.5))
    np.testing.assert_array_equal(r.velocity, [0.6, 0.8])
    r = emonav.orca_velocity([0, 0], [0, 0], [3.0, 4.0], params=emonav.AgentParams(max_speed=1.5))
    np.testing.assert_allclose(r.velocity, [0.9, 1.2], atol=1e-15)
    assert r.feasible and r.num_agent_lines == 0


def test_per_agent_parameters_are_kept_per_agent() -> None:
    crowd = emonav.Crowd(np.array([[0.0, 0], [5, 0], [10, 0]]), radius=[0.2, 0.3, 0.4])
    np.testing.assert_array_equal(crowd.radius, [0.2, 0.3, 0.4])
    assert crowd.agent_params(2).radius == 0.4
    assert crowd.agent_params(1).time_horizon == emonav.AgentParams().time_horizon


def test_preferred_velocity_slows_to_land_on_the_goal() -> None:
    v = preferred_velocities_towards(
        np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]]),
        np.array([[10.0, 0.0], [0.05, 0.0], [1.0, 1.0]]),
        np.array([1.3, 1.3, 1.3]),
        0.1,
    )
    np.testing.assert_allclose(v, [[1.3, 0.0], [0.5, 0.0], [0.0, 0.0]])


def test_time_and_steps_accumulate() -> None:
    crowd = emonav.Crowd(np.zeros((1, 2)), preferred_velocities=[[1.0, 0.0]], time_step=0.25)
    crowd.step(4)
    assert crowd.time == pytest.approx(1.0)
    np.testing.assert_allclose(crowd.positions, [[1.0, 0.0]])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"positions": np.zeros((3, 3))}, r"positions must have shape \(N, 2\), got \(3, 3\)"),
        ({"positions": np.zeros(4)}, r"positions must have shape \(N, 2\), got \(4,\)"),
        ({"positions": [[0, 0], [np.nan, 1]]}, r"positions\[1\] is not finite: \[nan, 1.0\]"),
        ({"velocities": np.zeros((2, 2))}, r"velocities must have shape \(3, 2\), got \(2, 2\)"),
        ({"velocities": [[0, 0], [0, np.inf], [0, 0]]}, r"velocities\[1\] is not finite"),
        ({"radius": -0.3}, r"agent 0: radius must be finite and > 0, got -0.3"),
        ({"radius": [0.3, 0.3, 0.0]}, r"agent 2: radius must be finite and > 0, got 0"),
        ({"radius": [0.3, 0.3]}, r"radius must be a scalar or have shape \(3,\), got \(2,\)"),
        ({"max_speed": [1, np.nan, 1]}, r"max_speed\[1\] is not finite: nan"),
        ({"max_neighbors": 2.5}, r"max_neighbors\[0\] must be an integer, got 2.5"),
        ({"max_neighbors": -1}, r"max_neighbors\[0\] must be in \[0, 100000\], got -1"),
        ({"time_horizon": 0}, r"agent 0: time_horizon must be finite and > 0, got 0"),
        ({"time_step": 0.0}, r"time_step must be finite and > 0, got 0.0"),
        ({"precision": "half"}, r"precision must be 'double' or 'float', got 'half'"),
        ({"positions": "abc"}, r"positions must be numeric"),
    ],
)
def test_bad_crowd_input_raises_value_error_naming_it(kwargs: dict, message: str) -> None:
    args = {"positions": np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), **kwargs}
    with pytest.raises(ValueError, match=message):
        emonav.Crowd(args.pop("positions"), **args)


def test_bad_updates_raise_and_change_nothing() -> None:
    crowd = emonav.Crowd(np.array([[0.0, 0.0], [1.0, 0.0]]))
    before = crowd.positions
    with pytest.raises(ValueError, match=r"positions\[1\] is not finite"):
        crowd.positions = [[5.0, 5.0], [np.nan, 0.0]]
    np.testing.assert_array_equal(crowd.positions, before)
    with pytest.raises(ValueError, match=r"preferred_velocities must have shape \(2, 2\)"):
        crowd.preferred_velocities = np.zeros((3, 2))
    with pytest.raises(ValueError, match=r"speed\[0\] must be >= 0, got -1.0"):
        crowd.steer_towards(np.zeros((2, 2)), -1.0)
    with pytest.raises(ValueError, match=r"steps must be an integer >= 0"):
        crowd.step(-1)
    with pytest.raises(ValueError, match=r"agent index 5 out of range for a crowd of 2"):
        crowd.agent_params(5)


def test_bad_agent_params_are_rejected_quoting_the_value() -> None:
    with pytest.raises(ValueError, match=r"radius must be finite and > 0, got -1"):
        emonav.AgentParams(radius=-1)
    with pytest.raises(ValueError, match=r"neighbor_dist must be finite and >= 0, got -0\.5"):
        emonav.AgentParams(neighbor_dist=-0.5)
    with pytest.raises(ValueError, match=r"max_neighbors must be an integer, got 1\.5"):
        emonav.AgentParams(max_neighbors=1.5)  # type: ignore[arg-type]


def test_bad_obstacles_are_rejected_naming_them() -> None:
    with pytest.raises(
        ValueError, match=r"obstacle segment 1 has zero length: \(2, 2\) - \(2, 2\)"
    ):
        emonav.ObstacleMap(segments=[[[0, 0], [1, 0]], [[2, 2], [2, 2]]])
    with pytest.raises(ValueError, match="obstacle polygon 0 must be listed counter-clockwise"):
        emonav.ObstacleMap(polygons=[[[0, 0], [0, 1], [1, 0]]])
    with pytest.raises(ValueError, match=r"segments must have shape \(K, 2, 2\), got \(2, 3\)"):
        emonav.ObstacleMap(segments=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"polygons\[0\]\[2\] is not finite"):
        emonav.ObstacleMap(polygons=[[[0, 0], [1, 0], [np.nan, 1]]])
    with pytest.raises(ValueError, match="obstacles must be an ObstacleMap, got list"):
        emonav.Crowd(np.zeros((1, 2)), obstacles=[[0, 0]])  # type: ignore[arg-type]


def test_obstacle_queries() -> None:
    walls = emonav.ObstacleMap(segments=[[[0, -1], [0, 1]]])
    np.testing.assert_allclose(walls.distance([[3.0, 0.0], [0.0, 4.0]]), [3.0, 3.0])
    np.testing.assert_array_equal(
        walls.intersects([[-1, 0], [-1, 2]], [[1, 0], [1, 2]]), [True, False]
    )
    assert walls.num_edges == 2
