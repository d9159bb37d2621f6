"""The rehearsal's target (issue #17): `emonav pepper-sim` replaying a real crowd and
`emonav run --tracks sim` driving the emulated Pepper over libqi, 20 seeded runs.

Each seed draws one episode of the replay benchmark (emonav.replay.generate_episodes: start and
goal across the walkable area through the crowd, a busy start time) on SCENE; the emulator
replays the scene from that time with the base at the start; `run` drives to the goal with a
time limit of the episode's. Prints one row per run and the totals; writes JSON with --json.

    python docs/experiments/rehearsal.py --scene hotel --runs 20 --json rehearsal_hotel.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import qi

from emonav.cli import main as emonav
from emonav.datasets import load_scene
from emonav.io import write_json
from emonav.naoqi import EmulatorProcess
from emonav.replay import generate_episodes


def one_run(scene: str, seed: int) -> dict[str, object]:
    episode = generate_episodes(load_scene(scene), 1, seed=seed)[0]
    sx, sy = episode.start
    gx, gy = episode.goal
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "run.jsonl"
        args = ["--scene", scene, f"--scene-start={episode.start_time}", f"--start={sx},{sy}"]
        with EmulatorProcess(args) as sim:
            code = emonav(["run", "--robot", sim.url, "--tracks", "sim", f"--goal={gx},{gy}",
                           f"--start={sx},{sy}", f"--max-time={episode.timeout}",
                           "--log", str(log)])  # fmt: skip
            session = qi.Session()
            session.connect(sim.url)
            stats = session.service("EmonavSim").getStats()
            pose = session.service("EmonavSim").truePose()
            session.close()
        end = json.loads(log.read_text().splitlines()[-1])["end"]
    return {
        "seed": seed, "exit": code, "reason": end["reason"], "reached": end["reached"],
        "cycles": end["cycles"], "collisions": stats["collisions"],
        "collisions_appeared": stats["collisions_appeared"],
        "collisions_standing": stats["collisions_standing"],
        "min_distance": stats["min_distance"], "distance_to_goal": math.dist(pose[:2], (gx, gy)),
        "episode": {"start": [sx, sy], "goal": [gx, gy], "start_time": episode.start_time},
    }  # fmt: skip


def cli() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="hotel")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    rows = []
    for seed in range(a.runs):
        r = one_run(a.scene, seed)
        rows.append(r)
        print(f"seed {seed:2d}: {r['reason']:<8} collisions while moving {r['collisions']} "
              f"(appeared {r['collisions_appeared']}), at rest {r['collisions_standing']}, "
              f"closest {r['min_distance']:.2f} m, {r['distance_to_goal']:.2f} m from the goal",
              flush=True)  # fmt: skip
    reached = sum(bool(r["reached"]) for r in rows)

    def total(key: str) -> int:
        return sum(int(r[key]) for r in rows)  # type: ignore[call-overload]

    collisions = total("collisions")
    appeared, standing = total("collisions_appeared"), total("collisions_standing")
    print(f"{a.scene}: reached {reached}/{len(rows)}, collisions while moving {collisions} "
          f"({appeared} with people seen < 1 s), with the base at rest {standing}")  # fmt: skip
    if a.json:
        write_json(a.json, {"scene": a.scene, "runs": rows, "reached": reached,
                            "collisions": collisions, "collisions_appeared": appeared,
                            "collisions_standing": standing})  # fmt: skip
    return 0 if reached == len(rows) and collisions == 0 else 1


if __name__ == "__main__":
    sys.exit(cli())
