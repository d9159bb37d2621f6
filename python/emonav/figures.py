"""Pictures of robot episodes, shared by `emonav bench nav --plots` and `emonav demo`: the scene
drawn on its empty background, robots drawn as robots (a body with a heading wedge, in colours
no emotion label uses), pedestrians by label with their comfort discs, a legend and the time.
One GIF writer for both."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon
from PIL import Image

from emonav import io, plots
from emonav._validate import FloatArray
from emonav.datasets import Scene
from emonav.navigation import COMFORT_DISTANCE
from emonav.replay import Episode, tracks_of, walls_of

#: The four labels' colours (every picture and the estimate report use them).
EMOTION_COLOURS = {"happy": "#f2b705", "angry": "#d62728", "sad": "#1f77b4", "neutral": "0.5"}
#: Robots (per planner, in order): none is an emotion's colour.
ROBOT_COLOURS = ("#2ca02c", "#e377c2", "#17becf", "#9467bd", "#8c564b", "#bcbd22")
GIF_FRAMES = 80  # at most; a longer episode skips steps

_CIRCLE = np.stack(
    [np.cos(np.linspace(0, 2 * np.pi, 25)), np.sin(np.linspace(0, 2 * np.pi, 25))], 1
)


def robot_colour(index: int) -> str:
    return ROBOT_COLOURS[index % len(ROBOT_COLOURS)]


def background_image(scene: Scene) -> Path | None:
    """The empty scene (``bg.png`` beside the reference image, in the same pixels) when there
    is one, else the reference image itself (which may show people who are not the replayed
    ones), else None."""
    ref = scene.reference_image
    if ref is None or not ref.exists():
        return None
    empty = ref.with_name("bg.png")
    if empty.exists() and empty != ref:
        with Image.open(empty) as a, Image.open(ref) as b:
            if a.size == b.size:
                return empty
    return ref


def scene_background(ax: Axes, scene: Scene) -> Callable[[np.ndarray], np.ndarray]:
    """Draws the scene's background image (in pixels, through the homography) or, without one,
    the obstacles and where people walk (in metres); returns the map from world points (N, 2)
    to the axes' coordinates."""
    image = background_image(scene)
    if image is not None and scene.homography is not None:
        ax.imshow(plt.imread(str(image)), cmap="gray")
        ax.set_axis_off()
        return lambda xy: scene.world_to_pixel(np.atleast_2d(xy))
    plots.draw_obstacles(ax, walls_of(scene))
    pos = scene.positions
    ax.plot(pos[:, 0], pos[:, 1], ",", color="0.75")
    ax.set_aspect("equal")
    return lambda xy: np.atleast_2d(xy)


def gif_palette(first: Image.Image) -> Image.Image:
    """A GIF palette for every frame of an animation: the label and robot colours exactly
    (an adaptive palette alone turns them grey against a photograph), black and white, and
    the rest adapted to the first frame (the background)."""
    fixed = [to_rgba(c)[:3] for c in (*EMOTION_COLOURS.values(), *ROBOT_COLOURS)]
    fixed += [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)]
    fixed_rgb = [round(255 * v) for c in fixed for v in c]
    adaptive = first.quantize(colors=256 - len(fixed), method=Image.Quantize.MEDIANCUT)
    rest = (adaptive.getpalette() or [])[: 3 * (256 - len(fixed))]
    out = Image.new("P", (1, 1))
    out.putpalette(fixed_rgb + rest + [0] * (768 - len(fixed_rgb) - len(rest)))
    return out


def robot_outline(position: FloatArray, heading: float, radius: float) -> FloatArray:
    """A robot glyph in world coordinates: its body disc with a wedge cut towards its heading
    (the nose), (K, 2)."""
    a = heading + np.linspace(0.35, 2 * np.pi - 0.35, 22)
    body = position + radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    nose = position + 1.6 * radius * np.array([math.cos(heading), math.sin(heading)])
    return np.vstack([nose, body, nose])


def _headings(traj: FloatArray) -> FloatArray:
    """Heading of a (T, 3) [t, x, y] trajectory at each row: its direction of travel, held
    while it stands."""
    d = np.diff(traj[:, 1:3], axis=0)
    out = np.zeros(len(traj))
    last = 0.0
    for k in range(len(traj)):
        step = d[min(k, len(d) - 1)] if len(d) else np.zeros(2)
        if np.hypot(*step) > 1e-6:
            last = math.atan2(step[1], step[0])
        out[k] = last
    return out


def _robot_artists(ax: Any, names: list[str]) -> tuple[dict[str, Any], dict[str, Polygon]]:
    """Per robot, its path so far (a line) and its glyph (a polygon), in its colour."""
    trails = {
        n: ax.plot([], [], "-", color=robot_colour(i), lw=1.5)[0] for i, n in enumerate(names)
    }
    bodies = {
        n: Polygon(np.zeros((3, 2)), fc=robot_colour(i), ec="black", lw=1.2, zorder=4)
        for i, n in enumerate(names)
    }
    for body in bodies.values():
        ax.add_patch(body)
    return trails, bodies


def _legend(ax: Any, names: list[str]) -> None:
    """The robots by name, then the labels with their comfort distances."""
    handles = [
        Line2D(
            [],
            [],
            marker=(3, 0, -90),
            ms=10,
            ls="",
            mfc=robot_colour(i),
            mec="black",
            label=f"robot: {n}",
        )
        for i, n in enumerate(names)
    ]
    handles += [
        Line2D([], [], marker="o", ls="", color=c, label=f"{e} (cd {COMFORT_DISTANCE[e]:.2f} m)")
        for e, c in EMOTION_COLOURS.items()
    ]
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))


def _set_discs(
    discs: PolyCollection,
    ids: Any,
    xy: Any,
    labels: dict[int, str],
    robots: dict[str, FloatArray],
    robot_radius: float,
    view: Callable[[Any], FloatArray],
) -> None:
    """Each pedestrian's comfort disc in its label's colour, edged black while a robot's body is
    inside."""
    verts, faces, edges, widths = [], [], [], []
    for pid, p in zip(ids, xy, strict=True):
        label = labels.get(int(pid), "neutral")
        cd = COMFORT_DISTANCE[label]
        inside = any(np.hypot(*(r - p)) - robot_radius < cd for r in robots.values())
        verts.append(view(p + cd * _CIRCLE))
        colour = EMOTION_COLOURS[label]
        faces.append(to_rgba(colour, 0.3))
        edges.append("black" if inside else to_rgba(colour, 0.9))
        widths.append(2.0 if inside else 1.0)
    discs.set_verts(verts)
    discs.set_facecolor(faces)
    discs.set_edgecolor(edges)
    discs.set_linewidth(widths)


def _blit_frames(
    fig: Any, ax: Any, moving: list[Any], update: Callable[[int], None], count: int
) -> list[Image.Image]:
    """`count` frames on one shared palette. Blitting: the scene, axes and legend are drawn
    once; each frame redraws only the `moving` artists."""
    for artist in moving:
        artist.set_animated(True)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    palette: Image.Image | None = None
    for frame in range(count):
        update(frame)
        canvas.restore_region(background)
        for artist in moving:
            ax.draw_artist(artist)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())).convert("RGB")
        palette = palette or gif_palette(rgb)
        frames.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    return frames


def animate_episode(
    scene: Scene,
    episode: Episode,
    trajectories: dict[str, FloatArray],
    labels: dict[int, str],
    path: Path,
    *,
    robot_radius: float = 0.3,
    dt: float = 0.1,
) -> Path:
    """A GIF of one episode: each robot (its glyph with heading, and its path so far), the
    pedestrians coloured by evaluation label with their comfort discs (edged black while a
    robot's body is inside), the start as a dot and the goal as a star, a legend, the time in
    the corner. `trajectories`: per planner, (T, 3) rows [t, x, y]."""
    fig, ax = plt.subplots(figsize=(7.6, 5.0), dpi=80)
    fig.subplots_adjust(left=0.02, right=0.76, top=0.98, bottom=0.02)
    view = scene_background(ax, scene)
    ax.plot(*view(np.array(episode.start))[0], "ko", ms=5)
    ax.plot(*view(np.array(episode.goal))[0], "k*", ms=12)
    discs = PolyCollection([], zorder=2)
    ax.add_collection(discs)
    peds = ax.scatter([], [], s=18, ec="black", lw=0.5, zorder=3)
    names = list(trajectories)
    headings = {n: _headings(trajectories[n]) for n in names}
    trails, bodies = _robot_artists(ax, names)
    _legend(ax, names)
    stamp = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", ha="left", fontsize=9,
                    color="white", bbox={"fc": "black", "alpha": 0.6, "lw": 0})  # fmt: skip
    tracks = tracks_of(scene)
    n_steps = max(len(t) for t in trajectories.values())
    every = max(1, math.ceil(n_steps / GIF_FRAMES))

    def update(frame: int) -> None:
        k = min(frame * every, n_steps - 1)
        ids, xy = tracks.at(episode.start_time + k * dt)
        robots = {n: trajectories[n][min(k, len(trajectories[n]) - 1), 1:3] for n in names}
        _set_discs(discs, ids, xy, labels, robots, robot_radius, view)
        peds.set_offsets(view(xy) if len(xy) else np.zeros((0, 2)))
        peds.set_facecolor([to_rgba(EMOTION_COLOURS[labels.get(int(i), "neutral")]) for i in ids])
        for n in names:
            j = min(k, len(trajectories[n]) - 1)
            trail = view(trajectories[n][: j + 1, 1:3])
            trails[n].set_data(trail[:, 0], trail[:, 1])
            bodies[n].set_xy(view(robot_outline(robots[n], headings[n][j], robot_radius)))
        stamp.set_text(f"{scene.name}  t = {k * dt:4.1f} s")

    moving = [discs, peds, stamp, *trails.values(), *bodies.values()]
    frames = _blit_frames(fig, ax, moving, update, math.ceil(n_steps / every))
    try:
        return io.write_with(
            path,
            lambda tmp: frames[0].save(
                tmp, format="GIF", save_all=True, append_images=frames[1:], duration=125, loop=0
            ),
        )
    finally:
        plt.close(fig)
