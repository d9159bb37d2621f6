"""EnKF-EM validation and speed figures (`emonav bench enkf`, `emonav bench perf`).

Synthetic truth: an ORCA crowd (emonav itself) whose pedestrians have τ, r, s drawn from the
IROS paper's Table I ranges, observed every 0.4 s with Gaussian position noise; after the
observation time, the estimator's P is compared with the truth. Speed: one update of a frame of
50 pedestrians with neighbours, against the ORCA queries it cannot avoid.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from emonav import _core
from emonav._validate import FloatArray
from emonav.enkf import EnkfEstimator, EnkfParams
from emonav.orca import Crowd, preferred_velocities_towards

TABLE_I = {"tau": (0.09, 2.21), "radius": (0.30, 0.92), "speed": (0.93, 2.33)}


def _spawn(rng: np.random.Generator, radius: FloatArray, side: float) -> FloatArray:
    """Positions in a side × side square with no two discs overlapping."""
    pts: list[FloatArray] = []
    for r in radius:
        for _ in range(10_000):
            p = rng.uniform(-side / 2, side / 2, 2)
            if all(np.linalg.norm(p - q) > r + rq for q, rq in zip(pts, radius, strict=False)):
                pts.append(p)
                break
        else:
            raise ValueError(f"cannot place {len(radius)} pedestrians in a {side} m square")
    return np.array(pts)


def synthetic_crowd(
    n: int = 40,
    seconds: float = 10.0,
    *,
    dt: float = 0.4,
    sigma: float = 0.05,
    side: float = 14.0,
    seed: int = 0,
) -> dict[str, Any]:
    """An ORCA crowd with Table I parameters walking between random goals, observed with noise.

    Returns truth (tau, radius, speed: (n,)), frames (list of (time, ids, noisy positions)),
    min_gap (n,): each pedestrian's smallest centre distance to another minus both radii, and
    slowed (n,): the share of the last 5 s in which each walked below 90 % of its preferred speed
    (held up by others)."""
    rng = np.random.default_rng(seed)
    truth = {k: rng.uniform(lo, hi, n) for k, (lo, hi) in TABLE_I.items()}
    pos = _spawn(rng, truth["radius"], side)
    crowd = Crowd(
        pos,
        radius=truth["radius"],
        time_horizon=truth["tau"],
        obstacle_time_horizon=truth["tau"],
        max_speed=EnkfParams().max_speed,
        neighbor_dist=EnkfParams().neighbor_dist,
        max_neighbors=EnkfParams().max_neighbors,
        time_step=dt,
    )
    goals = rng.uniform(-side / 2, side / 2, (n, 2))
    ids = np.arange(n) * 3 + 100
    frames = []
    min_gap = np.full(n, np.inf)
    slow: list[np.ndarray] = []
    steps = round(seconds / dt)
    for k in range(steps + 1):
        p = crowd.positions
        frames.append((k * dt, ids, p + rng.normal(0.0, sigma, p.shape)))
        d = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(n) * 1e9
        min_gap = np.minimum(min_gap, (d - truth["radius"][:, None] - truth["radius"][None]).min(1))
        arrived = np.linalg.norm(goals - p, axis=1) < 1.0
        goals[arrived] = rng.uniform(-side / 2, side / 2, (int(arrived.sum()), 2))
        crowd.preferred_velocities = preferred_velocities_towards(p, goals, truth["speed"], dt)
        crowd.step()
        if k < steps and (steps - k) * dt <= 5.0 + 1e-9:  # steps ending within the last 5 s
            speed = np.linalg.norm(crowd.positions - p, axis=1) / dt
            slow.append(speed < 0.9 * truth["speed"])
    slowed = np.mean(slow, axis=0) if slow else np.zeros(n)
    return {"truth": truth, "frames": frames, "ids": ids, "min_gap": min_gap, "slowed": slowed}


def synthetic_validation(
    n: int = 40,
    seconds: float = 10.0,
    *,
    sigma: float = 0.05,
    side: float = 25.0,
    seeds: tuple[int, ...] = (0, 1, 2),
    known_model: bool = False,
    overrides: dict[str, Any] | None = None,
) -> dict[str, float]:
    """Median absolute relative errors of s, r and τ after `seconds` of observation, and the
    coverage of the ensemble's 90 % interval, over crowds with the given seeds (n pedestrians in
    a side × side square). τ is split into pedestrians that came within 1 m of another's disc
    (interacted) and those that did not: alone, τ is unobservable. s is also split into walkers
    never held up by others over the last 5 s ("free") and those held up (below 90 % of their
    preferred speed) for more than half of it ("held_up"): while an ORCA constraint binds, the
    component of v_pref across it does not show in the walk.

    The estimator runs with its defaults but for what the truth fixes (σ, Table I's speed range,
    ORCA's combined radius r_i + r_j). With `known_model`, also the truth's preference model:
    constant but for turns at goals, i.e. no EM on v_pref and a small random walk
    (em_pref=False, floor_pref=0.03) — the defaults are for real people, who change pace.
    `overrides`: EnkfParams fields to change besides (e.g. {"pref_speed_noise_ratio": 1.0})."""
    params = EnkfParams(
        measurement_sigma=sigma,
        speed_min=TABLE_I["speed"][0],
        neighbors_estimated_radius=True,  # the truth is plain ORCA: combined radius r_i + r_j
    )
    if known_model:
        params = params.replace(em_pref=False, floor_pref=0.03)
    if overrides:
        params = params.replace(**overrides)
    rel: dict[str, list[float]] = {
        "speed": [],
        "radius": [],
        "tau_interacting": [],
        "tau_alone": [],
        "speed_free": [],
        "speed_held_up": [],
    }
    covered: dict[str, list[bool]] = {"speed": [], "radius": [], "tau": []}
    for seed in seeds:
        world = synthetic_crowd(n, seconds, sigma=sigma, side=side, seed=seed)
        est = EnkfEstimator(params.replace(seed=seed))
        for t, ids, xy in world["frames"]:
            est.update(t, ids, xy)
        final = est.estimates()
        truth = world["truth"]
        index = {int(i): k for k, i in enumerate(world["ids"])}
        for row, track in enumerate(final.id):
            k = index[int(track)]
            members = est.members(int(track))
            values = {
                "tau": members[:, 6],
                "radius": members[:, 7],
                "speed": np.hypot(members[:, 4], members[:, 5]),
            }
            means = {"tau": final.tau[row], "radius": final.radius[row], "speed": final.speed[row]}
            for name in ("speed", "radius"):
                rel[name].append(abs(means[name] - truth[name][k]) / truth[name][k])
            # Held up by others for most of the last 5 s, or never: s is observable only while
            # nobody constrains the walker (a binding ORCA constraint hides v_pref's component
            # across it).
            if world["slowed"][k] == 0.0 or world["slowed"][k] > 0.5:
                key = "speed_free" if world["slowed"][k] == 0.0 else "speed_held_up"
                rel[key].append(rel["speed"][-1])
            key = "tau_interacting" if world["min_gap"][k] < 1.0 else "tau_alone"
            rel[key].append(abs(means["tau"] - truth["tau"][k]) / truth["tau"][k])
            for name, v in values.items():
                lo, hi = np.quantile(v, [0.05, 0.95])
                covered[name].append(bool(lo <= truth[name][k] <= hi))
    out = {f"enkf_median_rel_error_{k}": float(np.median(v)) for k, v in rel.items() if v}
    out.update({f"enkf_coverage90_{k}": float(np.mean(v)) for k, v in covered.items()})
    out["enkf_coverage90_all"] = float(np.mean([c for v in covered.values() for c in v]))
    out["enkf_validation_pedestrians"] = float(len(rel["speed"]))
    out["enkf_validation_interacting"] = float(len(rel["tau_interacting"]))
    out["enkf_validation_free"] = float(len(rel["speed_free"]))
    out["enkf_validation_held_up"] = float(len(rel["speed_held_up"]))
    return out


def perf_figures(repeats: int = 5) -> dict[str, float]:
    """EnKF speed, measured side by side in one run (medians over repeats):

    - enkf_us_per_ped_frame: one update() of a frame of 50 pedestrians with neighbours, M = 64,
      per pedestrian;
    - orca_query_us: one single-agent ORCA query (OrcaSolver::velocity, the pedestrian among its
      20 nearest others, the estimator's ORCA parameters), timed in C++ on the same crowd;
    - enkf_vs_orca_limit_ratio: enkf_us_per_ped_frame ÷ (M × orca_query_us), the issue's
      definition: 1.0 would cost no more than M plain queries;
    - enkf_orca_share: update time ÷ the time spent in its own ORCA transitions (timed inside
      the estimator), i.e. the overhead of the filter around the ORCA work it does;
    - enkf_combined_radius_us_per_ped_frame, enkf_combined_radius_vs_orca_limit_ratio: the same
      with neighbors_estimated_radius (the model of ORCA crowds, `emonav bench enkf`'s), where
      each track's r is also updated from its neighbours' observations; measured after the
      defaults in the same run, against the same queries."""
    world = synthetic_crowd(50, 8.0, side=12.0, seed=7)
    configs = {
        "enkf": EnkfParams(members=64),
        "enkf_combined_radius": EnkfParams(members=64, neighbors_estimated_radius=True),
    }
    per_ped: dict[str, list[float]] = {name: [] for name in configs}
    per_query: list[float] = []
    share: list[float] = []
    for name, params in configs.items():  # the defaults first, exactly as before
        for _ in range(repeats):
            est = EnkfEstimator(params)
            frames = world["frames"]
            for t, ids, xy in frames[:3]:  # tracks start on their second frame
                est.update(t, ids, xy)
            before = est._impl.timing()
            spent = 0.0
            for t, ids, xy in frames[3:]:
                t0 = time.perf_counter()
                est.update(t, ids, xy)
                spent += time.perf_counter() - t0
            after = est._impl.timing()
            per_ped[name].append(spent / (len(frames[3:]) * 50))
            if name == "enkf":
                share.append((after[0] - before[0]) / (after[1] - before[1]))
                live = est.estimates()
                per_query.append(
                    _core._time_orca_queries(live.position, live.velocity, params, 200)
                )
    out: dict[str, float] = {}
    for name, times in per_ped.items():  # each run against the same repetition's queries
        ratios = np.array(times) / (configs[name].members * np.array(per_query))
        out[f"{name}_us_per_ped_frame"] = float(np.median(times)) * 1e6
        out[f"{name}_vs_orca_limit_ratio"] = float(np.median(ratios))
    out["orca_query_us"] = float(np.median(per_query)) * 1e6
    out["enkf_orca_share"] = float(np.median(share))
    return out
