"""emonav from Python: 12 people swap places around a pillar; prints who arrived and the
smallest gap between two people. Run: python examples/crowd_swap.py"""

from __future__ import annotations

import numpy as np

import emonav


def main() -> int:
    n = 12
    angle = 2 * np.pi * np.arange(n) / n
    start = 6.0 * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    pillar = emonav.ObstacleMap(polygons=[[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]])
    crowd = emonav.Crowd(start, obstacles=pillar, max_speed=2.0, time_horizon=3.0)
    speeds = np.linspace(1.0, 1.5, n)  # people walk at different speeds
    traj = crowd.simulate(600, -start, speeds, arrival_radius=0.05)  # (T + 1, n, 2)
    arrived = int((np.linalg.norm(traj[-1] + start, axis=1) < 0.05).sum())
    d = np.linalg.norm(traj[:, :, None] - traj[:, None, :], axis=3) + np.eye(n) * 1e9
    gap = d.min() - 2 * 0.3
    clearance = pillar.distance(traj.reshape(-1, 2)).min() - 0.3
    print(
        f"{arrived}/{n} arrived in {crowd.time:.1f} s; smallest gap {gap:.3f} m; "
        f"closest to the pillar {clearance:.3f} m"
    )
    return 0 if arrived == n and clearance >= -1e-9 else 1


if __name__ == "__main__":
    raise SystemExit(main())
