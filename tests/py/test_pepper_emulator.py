"""Pepper over the real NAOqi protocol: PepperLink, PepperCamera and `emonav run` against the
emulator (emonav.naoqi) served by libqi on loopback. The in-process emulator listens on a free
port and is closed after each test; the subprocess one (a killed robot) is always ended."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import qi  # installed by `make setup` (the pepper extra)

from emonav.datasets import Scene
from emonav.naoqi import Emulator, EmulatorProcess, Faults, decode, encode
from emonav.naoqi.camera import (
    BGR_SPACE,
    RGB_SPACE,
    Y_SPACE,
    YUV422_SPACE,
    YUV_SPACE,
)
from emonav.naoqi.server import APPEARED, MOVING_SPEED
from emonav.robot_link import PepperLink, RobotLinkError, connect
from emonav.robot_link.camera import CameraFaces, PepperCamera, parse_alimage


def standing_scene(people: dict[int, tuple[float, float]], seconds: float = 600.0) -> Scene:
    """People standing still for `seconds`, one row every 0.4 s."""
    t = np.arange(0.0, seconds, 0.4)
    rows = [(tt, i, x, y) for i, (x, y) in people.items() for tt in t]
    a = np.array(rows)
    return Scene(
        name="standing",
        source=Path("standing"),
        t=a[:, 0],
        ped_id=a[:, 1].astype(np.int64),
        x=a[:, 2],
        y=a[:, 3],
        time_step=0.4,
    )


@pytest.fixture
def make_emulator() -> Iterator[Any]:
    made: list[Emulator] = []

    def make(**kwargs: Any) -> Emulator:
        emu = Emulator(**kwargs)
        emu.listen("tcp://127.0.0.1:0")
        made.append(emu)
        return emu

    yield make
    for emu in made:
        emu.close()


@pytest.fixture
def client() -> Iterator[Any]:
    sessions: list[Any] = []

    def open_session(url: str) -> Any:
        s = qi.Session()
        s.connect(url)
        sessions.append(s)
        return s

    yield open_session
    for s in sessions:
        s.close()


def stats(emu: Emulator) -> dict[str, Any]:
    return emu.stats()


def test_collisions_are_split_by_the_bases_speed_and_how_long_the_person_was_seen() -> None:
    # Person 1 stands at (1, 0) from t = 0; person 2 appears at (3, 0) at t = 5 (scene time).
    rows = [(t, 1, 1.0, 0.0) for t in np.arange(0.0, 20.0, 0.4)]
    rows += [(t, 2, 3.0, 0.0) for t in np.arange(5.2, 20.0, 0.4)]
    a = np.array(rows)
    scene = Scene(
        name="two", source=Path("two"), t=a[:, 0], ped_id=a[:, 1].astype(np.int64),
        x=a[:, 2], y=a[:, 3], time_step=0.4,
    )  # fmt: skip
    emu = Emulator(scene=scene, scene_start=0.0)
    t0 = emu.crowd.scene_time(0.0)  # the monotonic clock's zero in scene time
    at = lambda t: t - t0  # noqa: E731 — monotonic time of scene time t

    def s() -> tuple[int, int, int]:
        return emu.collisions, emu.collisions_appeared, emu.collisions_standing

    emu._substep(at(2.0), 0.0, 0.0, 0.3)  # 1 m from person 1's centre: clear (0.55 m)
    assert s() == (0, 0, 0) and emu.min_distance == pytest.approx(0.7)
    emu._substep(at(2.1), 0.5, 0.0, 0.3)  # the moving base reaches person 1, seen for 2 s
    emu._substep(at(2.2), 0.6, 0.0, 0.3)  # the same contact goes on: counted once
    assert s() == (1, 0, 0)
    emu._substep(at(3.0), 0.0, 0.0, 0.0)  # clear again, at rest
    emu._substep(at(3.1), 0.5, 0.0, MOVING_SPEED)  # creeping at the threshold: at rest
    assert s() == (1, 0, 1)
    assert 0.2 < APPEARED
    emu._substep(at(5.4), 2.6, 0.0, 0.2)  # person 2, there for 0.2 s: "appeared"
    assert s() == (2, 1, 1)
    emu.close()


# -- ALMotion over the wire ---------------------------------------------------------------


def test_commands_reach_the_base_in_the_robot_frame_and_odometry_comes_back(
    make_emulator: Any,
) -> None:
    emu = make_emulator(start=(1.0, 2.0, math.pi / 2))
    with connect(emu.url, odometry_pose=(1.0, 2.0, math.pi / 2)) as link:
        s = link.read_state()
        assert s.position == pytest.approx((1.0, 2.0), abs=1e-9)
        assert s.heading == pytest.approx(math.pi / 2)
        link.send_velocity(0.2, 0.0)  # world +x is the robot's right (−y_R) when facing +y
        assert emu.base.target == pytest.approx((0.0, -0.2, 0.0), abs=1e-12)
        link.send_velocity(0.0, 0.3, 0.5)  # world +y is ahead
        assert emu.base.target == pytest.approx((0.3, 0.0, 0.5), abs=1e-12)
        link.send_velocity(0.0, 0.3, 0.0)
        time.sleep(0.25)
        link.send_velocity(0.0, 0.3, 0.0)
        time.sleep(0.25)
        s = link.read_state()
        x, y, th = emu.base.true_pose
        # The base accelerated at 0.3 m/s² towards +y in W; odometry says where it is.
        assert s.position == pytest.approx((x, y), abs=3e-3) and y > 2.02
        assert s.velocity[1] == pytest.approx(emu.base.velocity[0], abs=0.02)
        assert s.heading == pytest.approx(th, abs=1e-3)
    assert emu.base.target == (0.0, 0.0, 0.0)  # leaving the block stopped it
    assert emu.motion.stops >= 1


def test_move_saturates_to_peppers_move_config(make_emulator: Any, client: Any) -> None:
    emu = make_emulator()
    motion = client(emu.url).service("ALMotion")
    cfg = dict((k, v) for k, v in motion.getMoveConfig("Default"))
    assert cfg == {"MaxVelXY": 0.35, "MaxVelTheta": 1.0, "MaxAccXY": 0.3, "MaxAccTheta": 0.75}
    assert dict(motion.getMoveConfig("Max"))["MaxVelXY"] == 0.55
    motion.wakeUp()
    motion.move(0.6, 0.8, 5.0)  # 1 m/s at 53°: scaled to 0.35 keeping the direction
    assert emu.base.target == pytest.approx((0.21, 0.28, 1.0))
    motion.moveToward(0.5, 0.0, -1.0)  # normalised
    assert emu.base.target == pytest.approx((0.175, 0.0, -1.0))
    motion.stopMove()
    assert emu.base.target == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("call", "args", "message"),
    [
        ("move", ("fast", 0.0, 0.0), "x must be a number, got 'fast'"),
        ("move", (0.1, float("nan"), 0.0), "y must be finite, got nan"),
        ("move", (0.1, 0.0, float("inf")), "theta must be finite, got inf"),
        ("move", (True, 0.0, 0.0), "x must be a number, got True"),
        ("move", (0.1, None, 0.0), "y must be a number, got None"),
        ("moveToward", (2.0, 0.0, 0.0), r"each of x, y, theta must be in \[-1, 1\]"),
        ("moveToward", (0.5, [1], 0.0), r"y must be a number, got \[1\]"),
        ("getRobotPosition", ("yes",), "useSensors must be a bool, got 'yes'"),
        ("getMoveConfig", ("Fast",), "config must be Default, Min or Max"),
    ],
)
def test_the_emulator_refuses_bad_arguments_and_never_moves(
    make_emulator: Any, client: Any, call: str, args: tuple[Any, ...], message: str
) -> None:
    emu = make_emulator()
    motion = client(emu.url).service("ALMotion")
    motion.wakeUp()
    with pytest.raises(RuntimeError, match=message):
        getattr(motion, call)(*args)
    assert emu.motion.moves == 0 and emu.base.target == (0.0, 0.0, 0.0)
    assert emu.base.true_pose == (0.0, 0.0, 0.0)


def test_move_before_wake_up_is_refused(make_emulator: Any, client: Any) -> None:
    emu = make_emulator()
    motion = client(emu.url).service("ALMotion")
    with pytest.raises(RuntimeError, match="not awake"):
        motion.move(0.1, 0.0, 0.0)
    assert emu.base.target == (0.0, 0.0, 0.0)


# -- the watchdog and faults over the wire -------------------------------------------------


def test_the_watchdog_stops_the_base_when_commands_stop(make_emulator: Any) -> None:
    emu = make_emulator()
    with connect(emu.url, command_timeout=0.3) as link:
        link.start_watchdog()
        link.send_velocity(0.3, 0.0)
        time.sleep(0.6)
        assert link.stopped and "watchdog" in str(link.stop_reason)
        gap = emu.motion.last_stop - emu.motion.last_move
        assert 0.3 <= gap <= 0.4  # the thread wakes at the deadline (slack: a loaded machine)
        assert emu.base.target == (0.0, 0.0, 0.0)


def test_a_hung_read_does_not_keep_the_base_moving(make_emulator: Any) -> None:
    # Issue #22: a robot call that hangs holds the link's lock; the watchdog stops the base
    # beside it, within the command timeout of the last command.
    emu = make_emulator(faults=Faults(latency=1.0, methods=frozenset({"getRobotPosition"})))
    with connect(emu.url, command_timeout=0.3, call_timeout=2.0) as link:
        emu.faults.latency = 0.0
        link.read_state()
        emu.faults.latency = 1.0
        link.start_watchdog()
        link.send_velocity(0.3, 0.0)
        reader = threading.Thread(target=link.read_state)
        reader.start()
        time.sleep(0.45)
        assert reader.is_alive()  # still hung …
        assert emu.base.target == (0.0, 0.0, 0.0)  # … and the base was told to stop
        assert emu.motion.last_stop - emu.motion.last_move <= 0.4
        reader.join()
        assert link.stopped


def test_a_reply_that_never_comes_times_out_and_latches(make_emulator: Any) -> None:
    emu = make_emulator()
    with connect(emu.url, call_timeout=0.2) as link:
        link.send_velocity(0.2, 0.0)
        emu.set_fault("methods", "getRobotVelocity")
        emu.set_fault("drop", 1.0)
        emu.faults.hang = 1.0
        t0 = time.monotonic()
        with pytest.raises(RobotLinkError, match=r"getRobotVelocity did not answer within 0.2 s"):
            link.read_state()
        assert time.monotonic() - t0 < 0.5
        assert link.stopped and link.stop_confirmed and emu.base.target == (0.0, 0.0, 0.0)
        # The fault cleared, reset() brings the link back.
        emu.set_fault("drop", 0.0)
        with pytest.raises(RobotLinkError, match="call reset"):
            link.send_velocity(0.2, 0.0)
        link.reset()
        link.send_velocity(0.2, 0.0)
        assert emu.base.target[0] == pytest.approx(0.2)


def test_a_killed_emulator_latches_the_link_with_a_clear_reason() -> None:
    with EmulatorProcess() as sim:
        link = connect(sim.url)
        link.send_velocity(0.2, 0.0)
        sim.kill()
        with pytest.raises(RobotLinkError, match="reading the state failed"):
            link.read_state()
        assert link.stopped and not link.stop_confirmed
        assert "reading the state failed" in str(link.stop_reason)
        with pytest.raises(RobotLinkError, match="call reset"):
            link.send_velocity(0.1, 0.0)
        link.close()
    assert not sim.alive


# -- the head camera ------------------------------------------------------------------------


def test_colour_spaces_round_trip() -> None:
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (6, 8, 3), dtype=np.uint8)
    for space in (RGB_SPACE, BGR_SPACE):
        buf, layers = encode(img, space)
        assert layers == 3 and np.array_equal(decode(buf, 8, 6, layers, space), img)
    buf, layers = encode(img, BGR_SPACE)
    assert np.array_equal(np.frombuffer(buf, np.uint8).reshape(6, 8, 3), img[..., ::-1])
    buf, layers = encode(img, YUV_SPACE)
    assert layers == 3 and np.abs(decode(buf, 8, 6, 3, YUV_SPACE).astype(int) - img).max() <= 2
    grey = np.repeat(rng.integers(0, 256, (6, 8, 1), dtype=np.uint8), 3, axis=2)
    buf, layers = encode(grey, Y_SPACE)
    assert layers == 1 and np.array_equal(decode(buf, 8, 6, 1, Y_SPACE), grey)
    flat = np.repeat(np.repeat(img[:, ::2], 2, axis=1), 1, axis=0)  # equal pixel pairs
    buf, layers = encode(flat, YUV422_SPACE)
    assert layers == 2 and len(buf) == 6 * 8 * 2
    assert np.abs(decode(buf, 8, 6, 2, YUV422_SPACE).astype(int) - flat).max() <= 2
    with pytest.raises(ValueError, match=r"buffer of 10 bytes for a 8×6×3 image \(144 bytes\)"):
        decode(b"0" * 10, 8, 6, 3, RGB_SPACE)
    with pytest.raises(ValueError, match="colour space 12 is not one of"):
        encode(img, 12)


def test_alimage_layout_over_the_wire(make_emulator: Any, client: Any) -> None:
    emu = make_emulator(scene=standing_scene({1: (3.0, 0.0)}))
    video = client(emu.url).service("ALVideoDevice")
    images = {}
    for space in (RGB_SPACE, BGR_SPACE, YUV_SPACE, YUV422_SPACE, Y_SPACE):
        handle = video.subscribeCamera("t", 0, 1, space, 10)
        raw = video.getImageRemote(handle)
        assert len(raw) == 12
        w, h, layers, cs, _sec, _usec, buf, cam, left, top, right, bottom = raw
        assert (w, h, cs, cam) == (320, 240, space, 0)
        assert isinstance(buf, bytearray) and len(buf) == w * h * layers
        assert (left, top) == pytest.approx((math.radians(56.3) / 2, math.radians(43.7) / 2))
        assert (right, bottom) == pytest.approx((-left, -top))
        images[space] = parse_alimage(raw).image
        assert video.unsubscribe(handle)
    assert np.array_equal(images[RGB_SPACE], images[BGR_SPACE])
    for space in (YUV_SPACE, YUV422_SPACE):  # lossy: within the codec's rounding and pairing
        assert np.abs(images[space].astype(int) - images[RGB_SPACE]).mean() < 3
    assert video.subscribeCamera("t", 0, 2, 11, 10) == "t"
    assert video.subscribeCamera("t", 0, 2, 11, 10) == "t_0"  # NAOqi's suffix for a taken name
    for args, message in [
        (("t", 2, 2, 11, 10), "cameraIndex must be 0 .top. or 1"),
        (("t", 0, 5, 11, 10), "resolution must be one of"),
        (("t", 0, 2, 12, 10), "colorSpace must be one of"),
        (("t", 0, 2, 11, 60), r"fps must be in \[1, 30\]"),
        (("t", 0, "2", 11, 10), "resolution must be an int, got '2'"),
    ]:
        with pytest.raises(RuntimeError, match=message):
            video.subscribeCamera(*args)
    with pytest.raises(RuntimeError, match="no subscriber 'nobody'"):
        video.getImageRemote("nobody")


def astronaut_face() -> np.ndarray:
    import skimage.data as skdata

    img: np.ndarray = skdata.astronaut()
    return img[20:230, 150:330]  # her face, with some margin


def test_the_head_camera_gives_the_navigator_a_face_per_track(make_emulator: Any) -> None:
    # Person 7 stands 2 m ahead, slightly left; person 8 is behind the robot (unseen).
    emu = make_emulator(
        scene=standing_scene({7: (2.0, 0.3), 8: (-2.0, 0.0)}), faces=[astronaut_face()]
    )
    with connect(emu.url) as link:
        assert link.session is not None
        with PepperCamera(link.session) as camera:
            faces = CameraFaces(camera)
            state = link.read_state()
            got = faces(state, [7, 8], [[2.0, 0.3], [-2.0, 0.0]])
            assert list(got) == [7]
            e_f = got[7]
            assert e_f[0] == max(e_f)  # the shipped weights find her happy (test_face)
            assoc = faces.last_association
            assert math.degrees(abs(assoc.bearing_error[0])) < 2.0
            assert abs(assoc.range_error[0]) < 0.35 * 2.0
            frame = camera.read()
            assert frame.image.shape == (480, 640, 3)
            assert frame.intrinsics().fx == pytest.approx(
                320 / math.tan(math.radians(56.3) / 2), rel=1e-5
            )


def test_pepper_link_still_takes_a_plain_session_object() -> None:
    # Kept from the recording fake: a non-qi session (a user's own bridge) is called directly.
    calls: list[str] = []

    class Motion:
        def __getattr__(self, name: str) -> Any:
            return lambda *a: calls.append(name) or [0.0, 0.0, 0.0]

    class Session:
        def service(self, name: str) -> Any:
            return Motion()

    link = PepperLink(Session())
    link.send_velocity(0.1, 0.0)
    assert calls == ["wakeUp", "moveInit", "getRobotPosition", "getRobotVelocity", "move"]
