"""`emonav bench predict`: path prediction on the standard ETH/UCY protocol.

Protocol (Alahi et al. 2016, Gupta et al. 2018): every window of 20 consecutive annotated steps
of one pedestrian — consecutive meaning one annotation interval apart; a gap splits a track —
with the first 8 observed and the last 12 predicted; windows overlap (stride 1), so a track of
L consecutive steps gives L − 19. ADE is the mean distance over the 12 predicted steps, FDE the
distance at the last, both averaged over windows, in metres of the scene's file. The step is the
scene's annotation interval: 0.4 s except eth's Social-GAN file, whose rows are 0.667 s apart
(see emonav.datasets.sgan; most papers call it 0.4 s — the windows are the same, only the
physical time differs).

Methods, each given only the 8 observed steps of everyone present (and, for emonav, the scene's
earlier frames for its global patterns):

- ``cv``: the last observed velocity, (p₈ − p₇)/Δt, held for 12 steps.
- ``orca_default``: everyone present at the last observed step as an ORCA crowd with the default
  AgentParams (r 0.3 m, τ 2 s, neighbours within 5 m), velocity and preferred velocity the last
  observed velocity, simulated at Δt/4; no estimation, no global patterns.
- ``emonav``: EnKF-EM over the 8 observed frames of everyone present (a fresh estimator per
  observation window, so nobody's track is longer than the protocol's), TEM label → bounds →
  clamped P, then the Predictor with the heading field learnt online from every frame up to the
  last observed one (never later), at Δt; with its online adaptation (the default), the
  Predictor also scores its own earlier forecasts against those frames (forecast_adapter.hpp).

Coverage: the fraction of predicted positions of emonav whose error is at most 2σ (σ the
predicted 1-σ per axis): for an isotropic Gaussian that disc holds 1 − e⁻² = 86.5 %.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from emonav import io, plots
from emonav._validate import FloatArray, as_float_array, as_points
from emonav.datasets import Scene
from emonav.enkf import EnkfEstimator, EnkfParams
from emonav.orca import AgentParams, Crowd
from emonav.prediction import PredictionParams, Predictor
from emonav.tem import TEM, bounds, clamp, label

OBSERVED = 8
PREDICTED = 12
METHODS = ("emonav", "cv", "orca_default")
#: Probability mass of an isotropic 2-D Gaussian within 2σ of its mean.
NOMINAL_COVERAGE_2SIGMA = float(1.0 - np.exp(-2.0))


@dataclass(frozen=True)
class Windows:
    """Protocol windows. ped_id : (W,) int; t : (W, obs + pred) times [s]; xy : (W, obs + pred, 2)
    positions [m]; sorted by the time of the last observed step, then id."""

    ped_id: np.ndarray
    t: FloatArray
    xy: FloatArray

    def __len__(self) -> int:
        return len(self.ped_id)

    @property
    def t_obs(self) -> FloatArray:
        """(W,) time of the last observed step [s]."""
        return self.t[:, OBSERVED - 1]


def extract_windows(
    t: Any,
    ped_id: Any,
    xy: Any,
    time_step: float,
    *,
    observed: int = OBSERVED,
    predicted: int = PREDICTED,
) -> Windows:
    """Every window of observed + predicted consecutive steps of one pedestrian, from columnar
    rows (t (N,) [s], ped_id (N,), xy (N, 2) [m]; any order). Two rows of a pedestrian are
    consecutive when their times differ by time_step (within a quarter of it)."""
    tt = as_float_array(t, "t")
    ids = as_float_array(ped_id, "ped_id")
    pts = as_points(xy, "xy")
    if tt.ndim != 1 or ids.shape != tt.shape or len(pts) != len(tt):
        raise ValueError(
            f"t, ped_id, xy must have shapes (N,), (N,), (N, 2), got {tt.shape}, {ids.shape}, "
            f"{pts.shape}"
        )
    if not (np.isfinite(time_step) and time_step > 0):
        raise ValueError(f"time_step must be finite and > 0, got {time_step}")
    if observed < 2 or predicted < 1:
        raise ValueError(f"need observed ≥ 2 and predicted ≥ 1, got {observed}, {predicted}")
    length = observed + predicted
    order = np.lexsort((tt, ids))
    tt, ids, pts = tt[order], ids[order].astype(np.int64), pts[order]
    out_id: list[int] = []
    out_t: list[FloatArray] = []
    out_xy: list[FloatArray] = []
    bounds_ = np.flatnonzero(np.diff(ids) != 0) + 1
    for a, b in zip(np.r_[0, bounds_], np.r_[bounds_, len(ids)], strict=True):
        gaps = np.abs(np.diff(tt[a:b]) - time_step) > 0.25 * time_step
        cuts = np.r_[0, np.flatnonzero(gaps) + 1, b - a]
        for c0, c1 in itertools.pairwise(cuts):
            for s in range(a + c0, a + c1 - length + 1):
                out_id.append(int(ids[s]))
                out_t.append(tt[s : s + length])
                out_xy.append(pts[s : s + length])
    if not out_id:
        return Windows(np.zeros(0, np.int64), np.zeros((0, length)), np.zeros((0, length, 2)))
    w_t = np.array(out_t)
    w_id = np.array(out_id, dtype=np.int64)
    sort = np.lexsort((w_id, w_t[:, observed - 1]))
    return Windows(w_id[sort], w_t[sort], np.array(out_xy)[sort])


def scene_windows(scene: Scene) -> Windows:
    """The protocol's windows of a scene."""
    return extract_windows(scene.t, scene.ped_id, scene.positions, scene.time_step)


@dataclass(frozen=True)
class EmonavConfig:
    """How the emonav method turns the EnKF's estimates into predictor agents.

    start : "observed" (the last observation) or "filtered" (the posterior mean) position;
    velocity_mix : the current velocity is (1 − m) · the posterior mean + m · the last observed
    step's (p₈ − p₇)/Δt (0.5: the filter lags where tracks are smooth splines, as in zara01, and
    the last step is noisy where they are not, as in eth and hotel);
    clamp : use the TEM-clamped P (else the EnKF's own τ, r, s); bounds_from_raw : compute the
    bounds from the unclipped M·P (TEM.raw) rather than from E = clip(M·P, 0, 1). With the
    paper's matrix the happy row is ≤ 0, so the clipped E has h = 0 and TEM⁻¹ of its scaled
    copies lands far from P: the clamp then pins every pedestrian at the corners of the physical
    range (τ → 0.001 s, r → 0.24 m, s → 2.56 m/s, measured on hotel), which switches ORCA's
    reactions off. From the raw M·P the bounds are a ±γ band around P, as §V-A intends;
    clamp_speed : give v_pref the clamped preferred speed (else the EnKF's own; with the default
    pref_blend = 0 the predictor does not use v_pref at all); enkf : the estimator, M = 32 and
    floor_pref 0.1 m/s (the estimator's default 0.05 follows v_pref more slowly: ADE ÷ cv 0.79 on
    eth and 0.81 on hotel, against 0.80 and 0.825 with 0.1, but 1.004 on zara01, against 0.996);
    prediction : the predictor's parameters (horizon and dt are set from the scene; the online
    adaptation on, which PredictionParams leaves off by default)."""

    start: str = "observed"
    velocity_mix: float = 0.5
    clamp: bool = True
    bounds_from_raw: bool = True
    clamp_speed: bool = False
    enkf: EnkfParams = field(default_factory=lambda: EnkfParams(members=32, seed=0, floor_pref=0.1))
    prediction: PredictionParams = field(default_factory=lambda: PredictionParams(adapt=True))


@dataclass
class BenchResult:
    """Predictions of every method for every window (positions (W, pred, 2)), emonav's spread
    (W, pred), and the seconds each method took."""

    scene: Scene
    windows: Windows
    predictions: dict[str, FloatArray]
    sigma: FloatArray
    seconds: dict[str, float]

    def errors(self, method: str) -> FloatArray:
        """(W, pred) distances between predicted and annotated positions [m]."""
        truth = self.windows.xy[:, OBSERVED:]
        return np.asarray(np.linalg.norm(self.predictions[method] - truth, axis=2))


def _frame_ranges(scene: Scene) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    times, starts = np.unique(scene.t, return_index=True)
    return times, starts, np.r_[starts[1:], len(scene.t)]


def _orca_default(
    ids: np.ndarray, now: FloatArray, before: dict[int, FloatArray], dt: float
) -> FloatArray:
    vel = np.array(
        [
            (p - before[int(i)]) / dt if int(i) in before else np.zeros(2)
            for i, p in zip(ids, now, strict=True)
        ]
    ).reshape(-1, 2)
    sub = 4
    crowd = Crowd(
        now, velocities=vel, preferred_velocities=vel, params=AgentParams(), time_step=dt / sub
    )
    out = np.empty((len(ids), PREDICTED, 2))
    for k in range(PREDICTED):
        crowd.step(sub)
        out[:, k] = crowd.positions
    return out


def _emonav_agents(
    est: EnkfEstimator,
    config: EmonavConfig,
    last: dict[int, FloatArray],
    before: dict[int, FloatArray],
    dt: float,
) -> tuple[np.ndarray, dict[str, FloatArray]]:
    live = est.estimates()
    P = live.P
    tem = TEM()
    E = tem(P)
    lo, hi = bounds(tem.raw(P) if config.bounds_from_raw else E, label(E))
    # TEM clips E into [0, 1] (the happy row is ≤ 0 for every physical P), so TEM⁻¹ of the
    # bounds can leave the physical range: keep the clamped P inside the estimator's bounds.
    b = est.bounds
    phys_lo = np.array([b["tau"][0], b["radius"][0], b["speed"][0]])
    phys_hi = np.array([b["tau"][1], b["radius"][1], b["speed"][1]])
    Pc = np.clip(clamp(P, lo, hi) if config.clamp else P, phys_lo, phys_hi)
    pref = live.pref_velocity.copy()
    if config.clamp_speed:
        s = np.linalg.norm(pref, axis=1)
        moving = s > 1e-9
        pref[moving] *= (Pc[moving, 2] / s[moving])[:, None]
    sigma = np.empty(len(live))
    for k, i in enumerate(live.id):
        m = est.members(int(i))
        sigma[k] = float(np.sqrt(0.5 * (m[:, 0].var() + m[:, 1].var())))
    if config.start == "observed":
        pos = np.array([last[int(i)] for i in live.id]).reshape(-1, 2)
    else:
        pos = live.position
    vel = live.velocity
    if config.velocity_mix > 0:
        observed = np.array(
            [
                (last[int(i)] - before[int(i)]) / dt if int(i) in before else v
                for i, v in zip(live.id, live.velocity, strict=True)
            ]
        ).reshape(-1, 2)
        vel = (1.0 - config.velocity_mix) * vel + config.velocity_mix * observed
    return live.id, {
        "positions": pos,
        "velocities": vel,
        "pref_velocities": pref,
        "tau": Pc[:, 0],
        "radius": Pc[:, 1],
        "position_sigma": sigma,
    }


class _Frames:
    """The scene's frames: their times, and each one's rows [start, end) of the scene."""

    def __init__(self, scene: Scene) -> None:
        self.scene, self.positions = scene, scene.positions
        self.times, self.starts, self.ends = _frame_ranges(scene)

    def at(self, f: int) -> tuple[np.ndarray, FloatArray]:
        """(ids, positions) of frame f."""
        a, b = self.starts[f], self.ends[f]
        return self.scene.ped_id[a:b], self.positions[a:b]

    def before(self, f: int, dt: float) -> dict[int, FloatArray]:
        """{id: position} of the frame before f when it is one step dt earlier, else {}."""
        if f > 0 and abs(self.times[f] - self.times[f - 1] - dt) < 0.25 * dt:
            return {int(i): p for i, p in zip(*self.at(f - 1), strict=True)}
        return {}


def _emonav_forecast(
    predictor: Predictor, cfg: EmonavConfig, frames: _Frames, span: tuple[int, int], dt: float
) -> Any:
    """emonav's prediction of everyone present at frame span[1]: a fresh EnKF over the frames
    span[0] … span[1], then the predictor."""
    i_start, i_end = span
    est = EnkfEstimator(cfg.enkf)
    for f in range(i_start, i_end + 1):
        est.update(float(frames.times[f]), *frames.at(f))
    ids_now, now = frames.at(i_end)
    last = {int(i): p for i, p in zip(ids_now, now, strict=True)}
    return _emonav_predict(predictor, est, cfg, last, frames.before(i_end, dt), dt)


def _emonav_predict(
    predictor: Predictor,
    est: EnkfEstimator,
    config: EmonavConfig,
    last: dict[int, FloatArray],
    before: dict[int, FloatArray],
    dt: float,
) -> Any:
    """The predictor's forecast of the agents `_emonav_agents` makes of `est`, in the order of its
    `ids`."""
    ids, agents = _emonav_agents(est, config, last, before, dt)
    return predictor.predict(
        ids,
        agents["positions"],
        agents["velocities"],
        pref_velocities=agents["pref_velocities"],
        tau=agents["tau"],
        radius=agents["radius"],
        position_sigma=agents["position_sigma"],
    )


def _limited(windows: Windows, limit: int | None) -> tuple[Windows, FloatArray]:
    """The windows of the first `limit` observation instants (all without), and those instants."""
    groups = np.unique(windows.t_obs)
    if limit is None:
        return windows, groups
    groups = groups[:limit]
    keep = np.isin(windows.t_obs, groups)
    return Windows(windows.ped_id[keep], windows.t[keep], windows.xy[keep]), groups


def run(
    scene: Scene,
    *,
    config: EmonavConfig | None = None,
    limit: int | None = None,
    windows: Windows | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> BenchResult:
    """Every method on every window of `scene` (the first `limit` observation instants only,
    when given; or on the given `windows`, whose observed steps must be in the scene — the
    methods read nothing of a window but its observed steps and the scene's frames up to its
    last observed step)."""
    cfg = config if config is not None else EmonavConfig()
    windows, groups = _limited(scene_windows(scene) if windows is None else windows, limit)
    dt = scene.time_step
    frames = _Frames(scene)
    t_obs_all = windows.t_obs
    predictor = Predictor(cfg.prediction.replace(horizon=PREDICTED * dt, dt=dt))
    observed_upto = -1
    W = len(windows)
    predictions = {m: np.full((W, PREDICTED, 2), np.nan) for m in METHODS}
    sigma = np.full((W, PREDICTED), np.nan)
    seconds = dict.fromkeys(METHODS, 0.0)
    for g, t_obs in enumerate(groups):
        rows = np.flatnonzero(t_obs_all == t_obs)
        i_end = int(np.searchsorted(frames.times, t_obs - 1e-6))
        i_start = int(np.searchsorted(frames.times, t_obs - (OBSERVED - 1) * dt - 0.25 * dt))
        # Global patterns: every frame up to the last observed one, once, in time order.
        t0 = time.perf_counter()
        while observed_upto < i_end:
            observed_upto += 1
            predictor.observe(float(frames.times[observed_upto]), *frames.at(observed_upto))
        seconds["emonav"] += time.perf_counter() - t0
        # cv
        t0 = time.perf_counter()
        obs = windows.xy[rows, :OBSERVED]
        v = (obs[:, -1] - obs[:, -2]) / dt
        steps = dt * np.arange(1, PREDICTED + 1)
        predictions["cv"][rows] = obs[:, -1, None] + v[:, None] * steps[None, :, None]
        seconds["cv"] += time.perf_counter() - t0
        # everyone at the last observed frame, and the frame before
        ids_now, now = frames.at(i_end)
        index_now = {int(i): k for k, i in enumerate(ids_now)}
        t0 = time.perf_counter()
        orca = _orca_default(ids_now, now, frames.before(i_end, dt), dt)
        predictions["orca_default"][rows] = orca[[index_now[int(i)] for i in windows.ped_id[rows]]]
        seconds["orca_default"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        out = _emonav_forecast(predictor, cfg, frames, (i_start, i_end), dt)
        index = {int(i): k for k, i in enumerate(out.ids)}
        pick = [index[int(i)] for i in windows.ped_id[rows]]
        predictions["emonav"][rows] = out.positions[pick]
        sigma[rows] = out.sigma[pick]
        seconds["emonav"] += time.perf_counter() - t0
        if progress:
            progress(g + 1, len(groups))
    return BenchResult(scene, windows, predictions, sigma, seconds)


def report(r: BenchResult) -> dict[str, Any]:
    """The JSON report: {"scene", "windows", "methods": {name: {"ade", "fde", …}}, …}."""
    methods: dict[str, dict[str, float]] = {}
    for m in METHODS:
        e = r.errors(m)
        methods[m] = {
            "ade": float(e.mean()) if len(e) else float("nan"),
            "fde": float(e[:, -1].mean()) if len(e) else float("nan"),
            "seconds": round(r.seconds[m], 3),
        }
    e = r.errors("emonav")
    methods["emonav"]["coverage"] = float((e <= 2.0 * r.sigma).mean()) if len(e) else float("nan")
    methods["emonav"]["coverage_final"] = (
        float((e[:, -1] <= 2.0 * r.sigma[:, -1]).mean()) if len(e) else float("nan")
    )
    cv = methods["cv"]
    for m in ("emonav", "orca_default"):
        methods[m]["ade_over_cv"] = methods[m]["ade"] / cv["ade"]
        methods[m]["fde_over_cv"] = methods[m]["fde"] / cv["fde"]
    return {
        "scene": r.scene.name,
        "source": str(r.scene.source),
        "windows": len(r.windows),
        "pedestrians": len(np.unique(r.windows.ped_id)),
        "time_step_s": r.scene.time_step,
        "observed": OBSERVED,
        "predicted": PREDICTED,
        "coverage_interval": "disc of radius 2σ around each predicted position",
        "coverage_nominal": NOMINAL_COVERAGE_2SIGMA,
        "methods": methods,
    }


def format_table(rep: dict[str, Any]) -> str:
    lines = [
        f"scene {rep['scene']}: {rep['windows']} windows of {rep['pedestrians']} pedestrians, "
        f"Δt {rep['time_step_s']:.3f} s ({rep['observed']} observed, {rep['predicted']} predicted)",
        f"{'method':<14}{'ADE [m]':>9}{'FDE [m]':>9}{'ADE/cv':>8}{'FDE/cv':>8}{'2σ cover':>10}",
    ]
    for m, row in rep["methods"].items():
        cover = f"{row['coverage']:.3f}" if "coverage" in row else ""
        ratio_a = f"{row['ade_over_cv']:.3f}" if "ade_over_cv" in row else ""
        ratio_f = f"{row['fde_over_cv']:.3f}" if "fde_over_cv" in row else ""
        lines.append(
            f"{m:<14}{row['ade']:>9.3f}{row['fde']:>9.3f}{ratio_a:>8}{ratio_f:>8}{cover:>10}"
        )
    lines.append(f"(2σ coverage: nominal {NOMINAL_COVERAGE_2SIGMA:.3f} for an isotropic Gaussian)")
    return "\n".join(lines)


def write_plots(r: BenchResult, folder: Path, count: int = 6) -> list[Path]:
    """Two figures: the `count` windows where emonav's ADE was worst, and the `count` best."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    folder = Path(folder)
    ade = r.errors("emonav").mean(axis=1)
    order = np.argsort(ade, kind="stable")
    written: list[Path] = []
    colours = {"emonav": "#1f77b4", "cv": "#ff7f0e", "orca_default": "0.5"}
    for name, pick in (("worst", order[::-1][:count]), ("best", order[:count])):
        if len(pick) == 0:
            continue
        cols = min(3, len(pick))
        rows_ = int(np.ceil(len(pick) / cols))
        fig, axes = plt.subplots(rows_, cols, figsize=(4.2 * cols, 4.0 * rows_), squeeze=False)
        for ax, w in zip(axes.ravel(), pick, strict=False):
            xy = r.windows.xy[w]
            ax.plot(xy[:OBSERVED, 0], xy[:OBSERVED, 1], "k.-", label="observed")
            ax.plot(
                xy[OBSERVED - 1 :, 0], xy[OBSERVED - 1 :, 1], ".-", color="#2ca02c", label="truth"
            )
            for m in METHODS:
                p = np.vstack([xy[OBSERVED - 1], r.predictions[m][w]])
                ax.plot(p[:, 0], p[:, 1], "--" if m != "emonav" else "-", color=colours[m], label=m)
            final = r.predictions["emonav"][w, -1]
            ax.add_patch(
                Circle(tuple(final), 2 * r.sigma[w, -1], color=colours["emonav"], alpha=0.12)
            )
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(
                f"id {r.windows.ped_id[w]}, t {r.windows.t_obs[w]:.1f} s: ADE {ade[w]:.2f} m",
                fontsize=9,
            )
        for ax in axes.ravel()[len(pick) :]:
            ax.axis("off")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"{r.scene.name}: {name} windows of emonav (shaded: final 2σ)")
        fig.tight_layout()
        written.append(plots.save_figure(fig, folder / f"predict_{r.scene.name}_{name}.png"))
    return written


def write_json(r: BenchResult, path: Path) -> Path:
    return io.write_json(path, report(r))


def perf_figure(repeats: int = 21) -> dict[str, float]:
    """predict_us_50peds_48steps: one prediction of 50 pedestrians (the perf disc scene, 0.5
    people/m², walking to the antipodal point at 1.3 m/s) for 4.8 s at 0.1 s, timed in C++, the
    median over repeats, with a heading field learnt from 60 s of that crowd (so that the pattern
    look-ups are paid for); predict_us_50peds_80steps: the same for 8 s at 0.1 s. Both with the
    online adaptation on, as the benchmark runs it: every component is computed."""
    from emonav import _core
    from emonav.bench.perf import SPEED, disc_scene

    pos, goals = disc_scene(50)
    d = goals - pos
    vel = SPEED * d / np.linalg.norm(d, axis=1, keepdims=True)
    predictor = Predictor(PredictionParams(horizon=4.8, dt=0.1, adapt=True))
    crowd = Crowd(pos, velocities=vel, preferred_velocities=vel, time_step=0.4)
    ids = np.arange(50)
    for k in range(150):
        crowd.steer_towards(goals, SPEED)
        crowd.step()
        predictor.observe(0.4 * k, ids, crowd.positions)
    seconds = _core._time_prediction(predictor._impl, pos, vel, 4.8, 0.1, repeats)
    seconds_8 = _core._time_prediction(predictor._impl, pos, vel, 8.0, 0.1, repeats)
    return {
        "predict_us_50peds_48steps": float(seconds) * 1e6,
        "predict_us_50peds_80steps": float(seconds_8) * 1e6,
    }
