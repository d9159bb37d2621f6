"""Real-crowd loaders: exact rows of the published files, their quirks, and errors on bad files.

Tests that read the shared data folder skip, naming the paths tried, only when it is absent.
The rows checked here were read by hand from the files (the line numbers are given).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from emonav.datasets import (
    Scene,
    SceneObstacles,
    detect_format,
    find_data_root,
    load_mot,
    load_opentraj,
    load_scene,
    load_sgan,
    load_vsp,
    read_groups,
    read_homography,
    read_map_xml,
    read_vsp,
    registry,
)


@functools.cache
def _scene(name: str) -> Scene:
    return load_scene(name)


@pytest.fixture(scope="module")
def scene(data: Path) -> Callable[[str], Scene]:
    """``scene("eth")``: a known scene, loaded once per test session."""
    return _scene


def row(s: Scene, t: float, ped_id: int) -> tuple[float, float]:
    ids, xy = s.frame(t)
    (k,) = np.flatnonzero(ids == ped_id)
    return float(xy[k, 0]), float(xy[k, 1])


# --- the real files, row by row ------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "t", "ped_id", "xy"),
    [
        ("eth", 0.0, 1, (8.4568443, 3.5880664)),  # obsmat.txt line 1, frame 780
        ("eth", (8475 - 780) / 15, 182, (8.0327916, 6.0340271)),  # line 4000
        ("eth", (12381 - 780) / 15, 365, (12.708071, 5.3365408)),  # line 8908, the last
        ("hotel", 0.0, 1, (1.3983781, -5.7433032)),  # line 1, frame 1
        ("hotel", (9791 - 1) / 25, 203, (1.1003256, -6.7243693)),  # line 3000
        ("hotel", (13161 - 1) / 25, 314, (-1.0054894, 3.0621376)),  # line 4567, a 1-row track
        ("zara01", 0.0, 1, (-2.829260, 18.95935)),  # line 1, frame 1
        ("zara01", (4771 - 1) / 25, 74, (-1.414630, 19.54170)),  # line 2500
        ("zara01", (9011 - 1) / 25, 148, (-0.5906862, 5.435737)),  # line 5024
        ("eth-sgan", (800 - 780) / 15, 2, (13.64, 5.8)),  # biwi_eth.txt line 4
        ("eth-sgan", (9210 - 780) / 15, 210, (7.54, 6.33)),  # line 3000
        ("hotel-sgan", 0.0, 2, (0.51, -6.94)),  # biwi_hotel.txt line 2
        ("hotel-sgan", 18060 / 25, 420, (3.62, -5.63)),  # line 6543
        ("zara01-sgan", 9010 / 25, 148, (0.21909417912, 5.996088808)),  # line 5153
        ("zara03", 0.0, 1, (12.7752321543, 7.27912389126)),  # crowds_zara03.txt line 1
        ("students01", 0.0, 2, (11.4282554527, 3.22190729613)),  # students001.txt line 2
        ("students01", 4430 / 25, 390, (10.4361229259, 6.05026458254)),  # line 21813, the last
        ("pets09", 0.0, 9, (-4.1554, -7.3591)),  # gt.txt line 1
        ("pets09", (321 - 1) / 7, 14, (-9.6913, -4.295)),  # line 2000
        ("pets09", (795 - 1) / 7, 8, (-6.279, -0.33723)),  # line 4650
    ],
)
def test_rows_are_read_exactly(
    scene: Callable[[str], Scene],
    name: str,
    t: float,
    ped_id: int,
    xy: tuple[float, float],
) -> None:
    assert row(scene(name), t, ped_id) == xy


@pytest.mark.parametrize(
    ("name", "pedestrians", "rows", "instants", "minutes", "most", "time_step"),
    [
        ("eth", 360, 8908, 1448, 12.89, 27, 0.4),
        ("hotel", 390, 6544, 1168, 12.04, 18, 0.4),
        ("zara01", 148, 5024, 866, 6.01, 20, 0.4),
        ("zara01-vsp", 148, 5024, 866, 6.01, 20, 0.4),
        ("eth-sgan", 360, 5492, 876, 12.89, 27, 10 / 15),
        ("hotel-sgan", 389, 6543, 1168, 12.04, 18, 0.4),
        ("zara01-sgan", 148, 5153, 872, 6.01, 20, 0.4),
        ("zara03", 137, 5005, 754, 5.02, 18, 0.4),
        ("students01", 415, 21813, 444, 2.95, 75, 0.4),
        ("pets09", 19, 4650, 795, 1.89, 8, 1 / 7),
    ],
)
def test_scene_sizes_match_the_data_readme(
    scene: Callable[[str], Scene],
    name: str,
    pedestrians: int,
    rows: int,
    instants: int,
    minutes: float,
    most: int,
    time_step: float,
) -> None:
    s = scene(name)
    assert (s.num_pedestrians, s.num_rows, len(s.times()), s.max_at_once) == (
        pedestrians,
        rows,
        instants,
        most,
    )
    assert s.duration / 60 == pytest.approx(minutes, abs=0.005)
    assert s.time_step == pytest.approx(time_step, rel=1e-12)
    assert s.span[0] == 0.0
    order = np.lexsort((s.ped_id, s.t))
    np.testing.assert_array_equal(order, np.arange(s.num_rows))  # by time, then id


def test_a_track_is_one_pedestrian_in_time_order(
    scene: Callable[[str], Scene],
) -> None:
    t, xy = scene("eth").track(1)  # obsmat.txt lines 1-7: frames 780, 786, ..., 816
    np.testing.assert_allclose(t, np.arange(7) * 0.4, rtol=0, atol=1e-12)
    assert xy[1].tolist() == [9.1255301, 3.6585832]
    with pytest.raises(ValueError, match=r"pedestrian 19 is not in scene 'eth'"):
        scene("eth").track(19)  # seq_eth skips id 19
    ids, xy = scene("eth").frame(0.2)  # between two annotations
    assert ids.size == 0 and xy.shape == (0, 2)


def test_opentraj_extras(scene: Callable[[str], Scene]) -> None:
    eth, hotel, zara = scene("eth"), scene("hotel"), scene("zara01")
    assert len(eth.groups) == 61  # groups.txt: 66 lines, 4 only spaces, 1 empty at the end
    assert eth.groups[36].tolist() == [241, 242, 238]  # line 37 "241 242 238 238"
    assert zara.groups[-1].tolist() == [143, 144, 147]
    assert hotel.destinations.shape == (24, 2)
    assert hotel.destinations[0].tolist() == [0.0, -271090.02]  # "far along -y"
    assert eth.destinations[3].tolist() == [15.107171, 5.5659299]
    assert hotel.obstacles.circles.tolist() == [
        [-0.957, -5.126, 0.2],
        [-0.819, -1.760, 0.2],
        [-0.857, 1.917, 0.2],
    ]
    assert eth.obstacles.segments[0].tolist() == [[-0.793, -0.595], [14.167, -0.727]]
    assert eth.reference_image is not None and eth.reference_image.name == "reference.png"


def test_eth_and_hotel_positions_are_whole_pixels_through_the_homography(
    scene: Callable[[str], Scene],
) -> None:
    # The annotators clicked pixels: inv(H) of every position is a whole (u, v), which also
    # fixes H.txt's (row, col) order.
    for name, size in (("eth", (640, 480)), ("hotel", (720, 576))):
        s = scene(name)
        uv = s.world_to_pixel(s.positions)
        np.testing.assert_allclose(uv, np.round(uv), rtol=0, atol=1e-4)
        whole = np.round(uv)
        assert (whole.min(axis=0) >= 0).all() and (whole.max(axis=0) <= size).all()
        np.testing.assert_allclose(s.pixel_to_world(uv), s.positions, rtol=0, atol=1e-9)


def test_the_obstacles_line_up_with_eth_and_hotel(
    scene: Callable[[str], Scene],
) -> None:
    eth = scene("eth")
    walls = eth.obstacle_map()
    same = np.diff(eth.ped_id[np.lexsort((eth.t, eth.ped_id))]) == 0
    by_track = eth.positions[np.lexsort((eth.t, eth.ped_id))]
    assert not walls.intersects(by_track[:-1][same], by_track[1:][same]).any()
    assert walls.distance(eth.positions).min() > 0.4
    hotel = scene("hotel").obstacle_map()
    assert hotel.num_edges == 2 * 4 + 3 * 16
    # Each pillar is a 16-gon whose edges touch the circle: its centre is r from the edges.
    np.testing.assert_allclose(hotel.distance(scene("hotel").obstacles.circles[:, :2]), 0.2)


def test_zara01_map_first_four_segments_are_displaced_one_image_width(
    scene: Callable[[str], Scene],
) -> None:
    zara = scene("zara01")
    segs = zara.obstacles.segments
    assert segs.shape == (7, 2, 2)
    far = SceneObstacles(segments=segs[:4]).to_obstacle_map()
    car = SceneObstacles(segments=segs[4:]).to_obstacle_map()
    assert far.distance(zara.positions).min() > 3.3  # nowhere near anyone
    assert car.distance(zara.positions).min() < 0.1  # people walk past the parked car
    uv = zara.world_to_pixel(segs[:4].reshape(-1, 2))
    assert (uv[:, 0] < 0).all()  # left of the image
    moved = zara.world_to_pixel((segs[:4] + np.array([0.0, 15.6])).reshape(-1, 2))
    assert (moved[:, 0] > -5).all() and (moved[:, 0] < 720).all()  # back in it
    assert zara.homography is not None
    assert 720 * zara.homography[1, 0] == pytest.approx(15.6, abs=0.01)


def test_zara01_splines_reproduce_obsmat(data: Path, scene: Callable[[str], Scene]) -> None:
    obsmat, splines = scene("zara01"), scene("zara01-vsp")
    np.testing.assert_array_equal(splines.t, obsmat.t)
    np.testing.assert_array_equal(splines.ped_id, obsmat.ped_id)
    # obsmat prints 7 significant digits: 5e-6 m at 10-20 m
    np.testing.assert_allclose(splines.positions, obsmat.positions, rtol=0, atol=1e-5)
    # By hand: spline 1's first control point "279 -123 0 ..." (vsp line 3) is obsmat line 1
    # (frame 1: obsmat counts frames from 1, the splines from 0), through H · [288 - y, x + 360, 1].
    folder = data / "trajectories/UCY/zara01"
    h = read_homography(folder / "H.txt")
    w = h @ [288 + 123, 279 + 360, 1]
    np.testing.assert_allclose(w[:2] / w[2], [-2.829260, 18.95935], rtol=0, atol=1e-5)
    first = read_vsp(folder / "annotation.vsp")[0]
    assert (first.line, first.frame.tolist()[:3], first.x[0], first.y[0]) == (
        2,
        [0, 25, 55],
        279,
        -123,
    )
    # Read at obsmat's own frame numbers instead (no -1), they are off by the README's ~5 cm.
    errors = []
    for k, spline in enumerate(read_vsp(folder / "annotation.vsp")):
        t, xy = obsmat.track(k + 1)
        frames = t * 25 + 1
        ok = frames <= spline.frame[-1]
        u = np.interp(frames[ok], spline.frame, spline.x) + 360
        v = 288 - np.interp(frames[ok], spline.frame, spline.y)
        errors.append(np.hypot(*(obsmat.pixel_to_world(np.column_stack([u, v])) - xy[ok]).T))
    error = np.concatenate(errors)
    assert (error.mean(), error.max()) == pytest.approx((0.044, 0.106), abs=0.001)


def test_mot_world_columns_homography_and_flags(data: Path) -> None:
    s = load_mot(data / "video/PETS09-S2L1/gt/gt.txt")
    assert s.name == "PETS09-S2L1" and s.reference_image is not None
    assert s.reference_image.name == "000001.jpg"
    # gt.txt line 1: box 499,158 31.03x75.17: bottom centre (514.515, 233.17) at (-4.1554, -7.3591)
    np.testing.assert_allclose(
        s.pixel_to_world([[514.515, 233.17]]), [[-4.1554, -7.3591]], atol=0.1
    )
    gt = np.loadtxt(data / "video/PETS09-S2L1/gt/gt.txt", delimiter=",")
    bottom = np.column_stack([gt[:, 2] + gt[:, 4] / 2, gt[:, 3] + gt[:, 5]])
    error = np.hypot(*(s.pixel_to_world(bottom) - gt[:, 7:9]).T)
    assert np.median(error) < 0.03 and error.max() < 0.25  # one plane homography fits them all
    kept = load_mot(data / "video/PETS09-S2L1", keep_ignored=False)
    assert kept.num_rows == 4650 - 174


def test_the_sgan_zara01_file_is_an_affine_image_of_obsmat(
    scene: Callable[[str], Scene],
) -> None:
    obsmat, sgan = scene("zara01"), scene("zara01-sgan")
    pairs = {
        (round(t, 6), i): k for k, (t, i) in enumerate(zip(obsmat.t, obsmat.ped_id, strict=True))
    }
    k_sgan = [
        k
        for k, (t, i) in enumerate(zip(sgan.t, sgan.ped_id, strict=True))
        if (round(t, 6), i) in pairs
    ]
    k_obs = [
        pairs[(round(t, 6), i)] for t, i in zip(sgan.t[k_sgan], sgan.ped_id[k_sgan], strict=True)
    ]
    assert len(k_sgan) == 5024
    a = np.column_stack([obsmat.positions[k_obs], np.ones(len(k_obs))])
    fit, *_ = np.linalg.lstsq(a, sgan.positions[k_sgan], rcond=None)
    np.testing.assert_allclose(fit.T, [[-0.041, 0.9715, -5.086], [0.9195, 0.0, 6.539]], atol=1e-3)
    assert np.abs(a @ fit - sgan.positions[k_sgan]).max() < 2e-4


# --- finding the data ----------------------------------------------------------------------


def test_known_names_and_paths_resolve_to_the_same_scene(data: Path) -> None:
    eth = data / "trajectories/ETH/seq_eth"
    for source in (eth, eth / "obsmat.txt", "trajectories/ETH/seq_eth"):
        s = load_scene(source)
        assert (s.name, s.num_rows) == ("seq_eth", 8908)
    assert load_scene(data / "trajectories/UCY/zara01/annotation.vsp").num_rows == 5024
    assert load_scene(data / "trajectories/sgan/biwi_eth.txt").time_step == pytest.approx(2 / 3)
    assert load_scene(eth / "biwi_eth_10fps.txt").time_step == pytest.approx(2 / 3)
    assert load_scene(data / "video/PETS09-S2L1/gt/gt.txt").num_pedestrians == 19
    assert load_scene("hotel", data_root=data).name == "hotel"


def test_a_missing_data_folder_names_the_path_and_emonav_data(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("EMONAV_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(FileNotFoundError, match=re.escape(str(tmp_path / "nowhere"))) as err:
        load_scene("eth")
    assert "set EMONAV_DATA" in str(err.value)
    monkeypatch.delenv("EMONAV_DATA")
    monkeypatch.setattr(registry, "_REPO_ROOT", tmp_path / "repo")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match=r"tried .*shared/data.*set EMONAV_DATA"):
        find_data_root()
    (tmp_path / "work" / "repo").mkdir(parents=True)
    (tmp_path / "work" / "shared" / "data").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "work" / "repo")
    assert find_data_root().resolve() == (tmp_path / "work" / "shared" / "data").resolve()
    with pytest.raises(FileNotFoundError, match=r"scene 'eth': .*seq_eth does not exist"):
        load_scene("eth")
    with pytest.raises(FileNotFoundError, match=r"'nope' is neither a known scene \(eth, hotel"):
        load_scene("nope")


# --- malformed files -----------------------------------------------------------------------

ROW = "   {f}  {i}  {x}  0  {y}  0  0  0\n"


def _obsmat(folder: Path, rows: list[tuple[int, int, float, float]], extra: str = "") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    text = "".join(ROW.format(f=f, i=i, x=x, y=y) for f, i, x, y in rows) + extra
    (folder / "obsmat.txt").write_text(text)
    return folder


TRACK = [(0, 1, 0.0, 0.0), (6, 1, 0.5, 0.0), (6, 2, 1.0, 1.0), (12, 2, 1.5, 1.0)]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("18 2 2.0 0 1.0 0 0\n", r"obsmat.txt line 5: expected 8 numbers, got 7"),
        ("18 2 nan 0 1.0 0 0 0\n", r"obsmat.txt line 5: not finite: 'nan'"),
        ("18 2 x1 0 1.0 0 0 0\n", r"obsmat.txt line 5: not a number: 'x1'"),
        ("18.5 2 2.0 0 1.0 0 0 0\n", r"obsmat.txt line 5: frame must be a whole number"),
        (
            "6 1 2.0 0 1.0 0 0 0\n",
            r"obsmat.txt lines 2 and 5: pedestrian 1 appears twice in frame 6",
        ),
        (
            "3 2 2.0 0 1.0 0 0 0\n",
            r"obsmat.txt line 5: pedestrian 2 is at frame 3 after frame 12 on line 4",
        ),
    ],
)
def test_a_malformed_obsmat_line_is_named(tmp_path: Path, extra: str, message: str) -> None:
    folder = _obsmat(tmp_path / "seq", TRACK, extra)
    with pytest.raises(ValueError, match=message):
        load_opentraj(folder)


def test_a_small_obsmat_folder(tmp_path: Path) -> None:
    folder = _obsmat(tmp_path / "seq", TRACK, "\n  \n")  # blank lines are skipped
    (folder / "groups.txt").write_text("1 2 2\n\n")
    s = load_opentraj(folder)  # step 6 frames every 0.4 s: a 15 fps video
    assert s.t.tolist() == [0.0, 0.4, 0.4, 0.8] and s.ped_id.tolist() == [1, 1, 2, 2]
    assert s.time_step == pytest.approx(0.4) and [g.tolist() for g in s.groups] == [[1, 2]]
    assert load_opentraj(folder, fps=6.0).t.tolist() == [0.0, 1.0, 1.0, 2.0]
    (folder / "info.txt").write_text("This sequence was shot at 25 fps. A timestep of 0.4 seconds")
    with pytest.raises(ValueError, match=r"info.txt says the video is 25 fps, .* i.e. 15 fps"):
        load_opentraj(folder)
    (folder / "info.txt").unlink()
    (folder / "groups.txt").write_text("1 2\n2 99\n")
    with pytest.raises(ValueError, match=r"groups.txt line 2: pedestrian\(s\) \[99\] are not"):
        load_opentraj(folder)
    with pytest.raises(ValueError, match=r"bad.txt line 1: pedestrian id must be a whole number"):
        (tmp_path / "bad.txt").write_text("1 2.5\n")
        read_groups(tmp_path / "bad.txt")


def test_homography_and_map_errors_are_named(tmp_path: Path) -> None:
    (tmp_path / "H.txt").write_text("1 0 0\n0 1 0\n")
    with pytest.raises(ValueError, match=r"H.txt: expected 3 lines of 3 numbers, got 2"):
        read_homography(tmp_path / "H.txt")
    head = '<?xml version="1.0"?>\n<Trial xmlns="https://github.com/amiryanj/OpenTraj">\n<Lines>\n'
    cases = {
        '<Line x1="0" y1="0" x2="1" y2="1" />\n<Line x1="0" y1="0" x2="1" />\n': (
            r"map.xml line 5: <Line> lacks attribute\(s\) y2"
        ),
        '<Line x1="0" y1="0" x2="a" y2="1" />\n': r"map.xml line 4: not a number: 'a'",
        '<Line x1="1" y1="1" x2="1" y2="1" />\n': r"map.xml line 4: <Line> has zero length",
        '<Circle x="0" y="0" radius="0" />\n': r"map.xml line 4: <Circle> radius must be > 0",
        "<Polygon />\n": r"map.xml line 4: unsupported element <Polygon>",
        "<Line x1='0' \n": r"map.xml line 5: not well-formed XML",
    }
    for body, message in cases.items():
        (tmp_path / "map.xml").write_text(head + body + "</Lines>\n</Trial>\n")
        with pytest.raises(ValueError, match=message):
            read_map_xml(tmp_path / "map.xml")
    body = '<Line x1="0" y1="0" x2="1" y2="2" /></Lines><Circles><Circle x="3" y="4" radius="0.5"/>'
    (tmp_path / "map.xml").write_text(head + body + "</Circles></Trial>")
    m = read_map_xml(tmp_path / "map.xml")
    assert m.segments.tolist() == [[[0, 0], [1, 2]]] and m.circles.tolist() == [[3, 4, 0.5]]


def _vsp(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


SPLINES = (
    "2 - the number of splines\n"
    "2 - Num of control points\n"
    "0.0 0.0 0 90.0 - (2D point, m_id)\n"
    "-10.0 20.0 20 90.0 - (2D point, m_id)\n"
    "3 - Num of control points\n"
    "5.0 5.0 5 0.0\n"
    "5.0 15.0 15 0.0\n"
    "25.0 15.0 35 0.0\n"
)


def test_splines_are_sampled_on_the_grid_through_the_homography(tmp_path: Path) -> None:
    vsp = _vsp(tmp_path / "annotation.vsp", SPLINES)
    s = load_vsp(vsp, homography=np.eye(3))  # world = pixel (u, v)
    assert s.ped_id.tolist() == [1, 1, 2, 1, 2, 2]
    assert s.t.tolist() == [0.0, 0.4, 0.4, 0.8, 0.8, 1.2]  # frames 0, 10, 20, 30 at 25 fps
    np.testing.assert_allclose(
        s.positions,
        [[360, 288], [355, 278], [365, 278], [350, 268], [370, 273], [380, 273]],
        rtol=0,
        atol=1e-12,
    )
    with pytest.raises(FileNotFoundError, match=r"H.txt: no homography beside annotation.vsp"):
        load_vsp(vsp)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (SPLINES.replace("5.0 15.0 15 0.0", "5.0 15.0 15"), r" line 7: expected 4 numbers"),
        (SPLINES.replace("5.0 15.0 15 0.0", "5.0 15.0 4 0.0"), r" line 7: frame 4 does not come"),
        (SPLINES.replace("2 - the", "3 - the"), r": ends after 2 of the 3 splines"),
        (SPLINES + "1 - Num\n", r" line 9: more data after the 2 splines"),
        (SPLINES.replace("3 - Num", "4 - Num"), r" line 5: 4 control points announced"),
        (SPLINES.replace("5.0 5.0 5", "5.0 five 5"), r" line 6: not a number: 'five'"),
        (SPLINES.replace("2 - Num", "2.5 - Num"), r" line 2: expected the number of control"),
    ],
)
def test_a_malformed_spline_file_is_named(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ValueError, match=r"annotation.vsp" + message):
        read_vsp(_vsp(tmp_path / "annotation.vsp", text))


def test_sgan_and_mot_files(tmp_path: Path) -> None:
    sgan = tmp_path / "biwi_eth.txt"
    sgan.write_text("780\t1.0\t8.46\t3.59\n790\t1.0\t9.57\t3.79\n")
    s = load_sgan(sgan)
    assert s.t.tolist() == [0.0, 10 / 15] and s.time_step == 10 / 15  # the real 15 fps step
    assert load_sgan(sgan, fps=25).time_step == 0.4  # the papers' convention
    sgan.write_text("780\t1.0\t8.46\t3.59\n790\t1.0\t9.57\n")
    with pytest.raises(ValueError, match=r"biwi_eth.txt line 2: expected 4 numbers, got 3"):
        load_sgan(sgan)
    seq = tmp_path / "SEQ"
    (seq / "gt").mkdir(parents=True)
    (seq / "seqinfo.ini").write_text("[Sequence]\nname=SEQ\nframeRate=5\n")
    gt = seq / "gt" / "gt.txt"
    gt.write_text("1,3,10,10,4,8,1,1.0,2.0,0\n2,3,12,10,4,8,0,1.5,2.0,0\n")
    m = load_mot(seq)
    assert (m.t.tolist(), m.x.tolist(), m.time_step) == ([0.0, 0.2], [1.0, 1.5], 0.2)
    assert m.homography is None and load_mot(seq, keep_ignored=False).num_rows == 1
    gt.write_text("1,3,10,10,4,8,1,1.0,2.0,0\n2,3,12,10,4,8,0,1.5,2.0\n")
    with pytest.raises(ValueError, match=r"gt.txt line 2: expected 10 numbers, got 9"):
        load_mot(seq)
    gt.write_text("1,3,10,10,4,8,1,-1,-1,-1\n")
    with pytest.raises(ValueError, match=r"gt.txt line 1: world coordinates are -1"):
        load_mot(gt)
    assert [detect_format(p) for p in (seq, gt, sgan, seq / "seqinfo.ini")[:3]] == [
        "mot",
        "mot",
        "sgan",
    ]
    with pytest.raises(ValueError, match=r"seqinfo.ini line 1: unknown format: 1 fields"):
        detect_format(seq / "seqinfo.ini")


# --- the Scene itself -----------------------------------------------------------------------


def _small(t: list[float], ids: list[int], x: list[float], **kw: Any) -> Scene:
    a = np.asarray
    y = np.zeros(len(x))
    return Scene(name="s", source=Path("."), t=a(t, float), ped_id=a(ids), x=a(x, float), y=y, **kw)


def test_scene_sorts_checks_and_freezes() -> None:
    s = _small([0.4, 0.0, 0.0], [1, 2, 1], [3, 2, 1], time_step=0.4)
    assert (s.t.tolist(), s.ped_id.tolist(), s.x.tolist()) == ([0, 0, 0.4], [1, 2, 1], [1, 2, 3])
    with pytest.raises(ValueError, match="read-only"):
        s.x[0] = 5.0
    with pytest.raises(ValueError, match=r"pedestrian 1 appears twice at t = 0.0 s"):
        _small([0, 0], [1, 1], [0, 1], time_step=1)
    with pytest.raises(ValueError, match=r"\(x, y\)\[1\] is not finite"):
        _small([0, 1], [1, 1], [0, np.nan], time_step=1)
    with pytest.raises(ValueError, match=r"ped_id\[1\] must be a whole number, got 1.5"):
        _small([0, 1], [1, 1.5], [0, 1], time_step=1)  # type: ignore[list-item]
    with pytest.raises(ValueError, match=r"time_step must be finite and > 0, got 0"):
        _small([0], [1], [0], time_step=0)
    with pytest.raises(ValueError, match=r"groups\[0\] names pedestrians not in the scene: \[7\]"):
        _small([0], [1], [0], time_step=1, groups=(np.array([1, 7]),))
    with pytest.raises(ValueError, match=r"scene 's' has no homography"):
        s.world_to_pixel([[0.0, 0.0]])


def test_circles_become_counter_clockwise_polygons_that_cover_them() -> None:
    obstacles = SceneObstacles(circles=np.array([[1.0, 2.0, 0.5]]))
    (poly,) = obstacles.circle_polygons(vertices=8)
    x, y = poly.T
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # counter-clockwise
    np.testing.assert_allclose(np.hypot(x - 1, y - 2), 0.5 / np.cos(np.pi / 8))
    np.testing.assert_allclose(obstacles.to_obstacle_map(circle_vertices=8).distance([[1, 2]]), 0.5)
    with pytest.raises(ValueError, match=r"segments\[0\] has zero length"):
        SceneObstacles(segments=np.array([[[1.0, 1], [1, 1]]]))
    with pytest.raises(ValueError, match=r"circles\[0\] radius must be > 0, got -1"):
        SceneObstacles(circles=np.array([[0.0, 0, -1]]))
