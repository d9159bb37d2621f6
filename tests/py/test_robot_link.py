"""Robot links (emonav.robot_link): frames, the watchdog, link drops (the control loop:
test_loop.py)."""

from __future__ import annotations

import math
import sys
import time
import types
from typing import Any

import pytest

from emonav.navigation import robot_state
from emonav.robot_link import (
    PEPPER_MAX_SPEED,
    PepperLink,
    RobotLinkError,
    SimulatedClock,
    SimulatedLink,
    connect,
)


class FakeMotion:
    """ALMotion as NAOqi serves it: records every call; `fail` names methods that raise."""

    def __init__(self, pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        self.pose = list(pose)
        self.velocity_R = [0.0, 0.0, 0.0]
        self.calls: list[tuple[Any, ...]] = []
        self.fail: set[str] = set()

    def _record(self, name: str, *args: Any) -> None:
        self.calls.append((name, *args))
        if name in self.fail:
            raise RuntimeError(f"{name}: connection to the robot lost")

    def wakeUp(self) -> None:
        self._record("wakeUp")

    def moveInit(self) -> None:
        self._record("moveInit")

    def move(self, x: float, y: float, theta: float) -> None:
        self._record("move", x, y, theta)

    def stopMove(self) -> None:
        self._record("stopMove")

    def getRobotPosition(self, use_sensors: bool) -> list[float]:
        self._record("getRobotPosition", use_sensors)
        return list(self.pose)

    def getRobotVelocity(self) -> list[float]:
        self._record("getRobotVelocity")
        return list(self.velocity_R)

    def named(self, name: str) -> list[tuple[Any, ...]]:
        return [c for c in self.calls if c[0] == name]


class FakeSession:
    """A qi.Session serving one ALMotion."""

    def __init__(self, motion: FakeMotion) -> None:
        self.motion = motion
        self.closed = False
        self.connected_to: str | None = None

    def service(self, name: str) -> FakeMotion:
        if name != "ALMotion":
            raise RuntimeError(f"no service {name}")
        return self.motion

    def connect(self, url: str) -> None:
        self.connected_to = url

    def close(self) -> None:
        self.closed = True


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def pepper(
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0), **options: Any
) -> tuple[PepperLink, FakeMotion]:
    motion = FakeMotion(pose)
    return PepperLink(FakeSession(motion), **options), motion


# -- frames ---------------------------------------------------------------------------------


def test_pepper_velocity_is_reported_in_the_world_frame() -> None:
    link, motion = pepper((0.0, 0.0, math.pi / 2))
    motion.velocity_R = [0.3, 0.1, 0.0]  # forward 0.3, left 0.1, robot frame
    v = link.read_state().velocity
    assert v == pytest.approx((-0.1, 0.3), abs=1e-12)


def test_odometry_is_registered_to_the_world_frame() -> None:
    # Odometry origin at (1, 0) in W, rotated by π/2; the robot at (1, 0, 0) in odometry.
    link, motion = pepper((1.0, 0.0, 0.0), odometry_pose=(1.0, 0.0, math.pi / 2))
    s = link.read_state()
    assert s.position == pytest.approx((1.0, 1.0), abs=1e-12)
    assert s.heading == pytest.approx(math.pi / 2)
    motion.pose = [0.0, 0.0, 3.0]  # heading wraps into (−π, π]
    assert link.read_state().heading == pytest.approx(3.0 + math.pi / 2 - 2 * math.pi)
    with pytest.raises(ValueError, match="odometry_pose must be 3 finite numbers"):
        pepper(odometry_pose=(0.0, math.nan, 0.0))


def test_commands_are_clamped_to_peppers_limits_keeping_the_direction() -> None:
    link, motion = pepper()
    link.send_velocity(0.6, 0.8, 5.0)  # 1 m/s at 53°, 5 rad/s
    _, x, y, w = motion.named("move")[-1]
    assert math.hypot(x, y) == pytest.approx(PEPPER_MAX_SPEED)
    assert (x, y) == pytest.approx((0.6 * 0.35, 0.8 * 0.35))
    assert w == pytest.approx(1.0)
    link.send_velocity(0.0, 0.0, -5.0)
    assert motion.named("move")[-1][3] == pytest.approx(-1.0)


def test_a_malformed_reading_from_the_robot_latches_the_link() -> None:
    link, motion = pepper()
    motion.pose = [0.0, math.nan, 0.0]
    with pytest.raises(RobotLinkError, match="reading the state failed"):
        link.read_state()
    assert link.stopped and motion.named("stopMove")


# -- the watchdog ---------------------------------------------------------------------------


def test_watchdog_stops_and_latches_after_the_command_timeout() -> None:
    clock = FakeClock()
    link, motion = pepper(clock=clock, command_timeout=0.3)
    clock.now += 10.0
    assert not link.check()  # nothing commanded yet: nothing to stop
    link.send_velocity(0.2, 0.0)
    clock.now += 0.29
    assert not link.check() and not motion.named("stopMove")
    link.send_velocity(0.2, 0.0)  # a fresh command re-arms it
    clock.now += 0.29
    assert not link.check()
    clock.now += 0.02
    assert link.check()
    assert len(motion.named("stopMove")) == 1
    assert link.stop_reason is not None and "watchdog" in link.stop_reason
    assert link.last_command == (0.0, 0.0, 0.0)
    with pytest.raises(RobotLinkError, match=r"stopped \(watchdog.*call reset\(\)"):
        link.send_velocity(0.1, 0.0)
    assert len(motion.named("move")) == 2
    link.reset()
    assert not link.stopped
    link.send_velocity(0.1, 0.0)
    assert len(motion.named("move")) == 3


def test_a_late_command_is_refused_even_before_check_runs() -> None:
    clock = FakeClock()
    link, motion = pepper(clock=clock)
    link.send_velocity(0.2, 0.0)
    clock.now += 0.5
    with pytest.raises(RobotLinkError, match="watchdog"):
        link.send_velocity(0.2, 0.0)
    assert motion.named("stopMove") and len(motion.named("move")) == 1


def test_a_clock_that_jumps_backwards_latches_instead_of_disarming() -> None:
    # Issue #22: with age = now − last command, a backwards jump made the age negative and the
    # watchdog never fired.
    clock = FakeClock()
    link, motion = pepper(clock=clock)
    link.send_velocity(0.2, 0.0)
    clock.now -= 5.0
    assert link.check()
    assert "the clock went back 5.000 s" in str(link.stop_reason)
    assert motion.calls[-1] == ("stopMove",)


def test_the_watchdog_thread_keeps_its_own_monotonic_time() -> None:
    # The injected clock is frozen (as a stalled or jumped clock would be): the thread still
    # stops the robot at the timeout, on time.monotonic.
    clock = FakeClock()
    link, _ = pepper(clock=clock, command_timeout=0.1)
    link.start_watchdog()
    link.send_velocity(0.2, 0.0)
    sent = time.monotonic()
    while not link.stopped and time.monotonic() - sent < 2.0:
        time.sleep(0.002)
    assert 0.1 <= time.monotonic() - sent <= 0.2
    assert "watchdog: no command for 0.1" in str(link.stop_reason)
    link.close()


def test_stop_disarms_the_watchdog_without_latching() -> None:
    clock = FakeClock()
    link, motion = pepper(clock=clock)
    link.send_velocity(0.2, 0.0)
    link.stop()
    clock.now += 5.0
    assert not link.check() and not link.stopped
    assert len(motion.named("stopMove")) == 1
    link.send_velocity(0.1, 0.0)  # stop is not a latch


def test_background_watchdog_stops_a_hung_loop() -> None:
    link, motion = pepper(command_timeout=0.05)
    link.start_watchdog()
    assert link.watchdog_running
    link.send_velocity(0.2, 0.0)
    deadline = time.monotonic() + 2.0
    while not link.stopped and time.monotonic() < deadline:
        time.sleep(0.01)
    assert link.stopped and motion.named("stopMove")
    link.close()
    assert not link.watchdog_running


# -- link drops and bad commands ------------------------------------------------------------


def test_a_raising_service_call_stops_latches_and_refuses_until_reset() -> None:
    link, motion = pepper()
    link.send_velocity(0.2, 0.0)
    motion.fail.add("move")
    with pytest.raises(RobotLinkError, match=r"sending a velocity failed.*told to stop \(done\)"):
        link.send_velocity(0.2, 0.1)
    assert link.stopped and link.stop_confirmed
    assert motion.calls[-1] == ("stopMove",)
    motion.fail.clear()  # even with the link back, nothing moves before reset
    with pytest.raises(RobotLinkError, match="call reset"):
        link.send_velocity(0.2, 0.0)
    assert len(motion.named("move")) == 2
    link.read_state()  # reading is still allowed
    link.reset()
    link.send_velocity(0.2, 0.0)
    assert len(motion.named("move")) == 3


def test_when_the_stop_fails_too_the_link_says_so() -> None:
    link, motion = pepper()
    motion.fail |= {"getRobotPosition", "stopMove"}
    with pytest.raises(RobotLinkError, match="that failed too"):
        link.read_state()
    assert link.stopped and not link.stop_confirmed
    assert motion.named("stopMove")  # attempted
    with pytest.raises(RobotLinkError, match="could not stop the robot"):
        link.stop()


@pytest.mark.parametrize(
    "command", [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)]
)
def test_a_non_finite_command_is_refused_and_stops_the_robot(
    command: tuple[float, float, float],
) -> None:
    link, motion = pepper()
    link.send_velocity(0.2, 0.0)
    with pytest.raises(ValueError, match="velocity command must be finite"):
        link.send_velocity(*command)
    assert len(motion.named("move")) == 1 and motion.calls[-1] == ("stopMove",)
    assert link.stopped and "non-finite" in str(link.stop_reason)


def test_a_non_numeric_command_is_refused_and_stops_the_robot() -> None:
    link, motion = pepper()
    with pytest.raises(ValueError, match="vx must be a number, got 'fast'"):
        link.send_velocity("fast", 0.0)  # type: ignore[arg-type]
    assert link.stopped and motion.named("stopMove") and not motion.named("move")


# -- context manager and close --------------------------------------------------------------


def test_context_manager_stops_on_an_exception_and_closes() -> None:
    motion = FakeMotion()
    with (
        pytest.raises(RuntimeError, match="planner blew up"),
        PepperLink(FakeSession(motion)) as link,
    ):
        link.send_velocity(0.3, 0.0)
        raise RuntimeError("planner blew up")
    assert motion.calls[-1] == ("stopMove",)
    assert link.closed
    with pytest.raises(RobotLinkError, match="closed"):
        link.send_velocity(0.1, 0.0)


def test_context_manager_stops_on_normal_exit_and_reports_a_failed_stop() -> None:
    motion = FakeMotion()
    with PepperLink(FakeSession(motion)) as link:
        link.send_velocity(0.3, 0.0)
    assert motion.calls[-1] == ("stopMove",) and link.closed
    motion2 = FakeMotion()
    with (
        pytest.raises(RobotLinkError, match="could not stop"),
        PepperLink(FakeSession(motion2)) as link2,
    ):
        link2.send_velocity(0.3, 0.0)
        motion2.fail.add("stopMove")
    assert link2.closed


# -- connect ---------------------------------------------------------------------------------


def test_connect_without_qi_names_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "qi", None)  # import qi → ImportError
    with pytest.raises(ImportError, match=r"`qi` package \(libqi-python\): `pip install qi`"):
        connect("tcp://192.168.1.10:9559")
    with pytest.raises(ValueError, match="url must look like"):
        connect("192.168.1.10")


def _fake_qi(motion: FakeMotion, *, refuse: bool = False) -> types.ModuleType:
    module = types.ModuleType("qi")
    sessions: list[FakeSession] = []

    class Session(FakeSession):
        def __init__(self) -> None:
            super().__init__(motion)
            sessions.append(self)

        def connect(self, url: str) -> None:
            if refuse:
                raise RuntimeError("Connection refused")
            super().connect(url)

    module.Session = Session  # type: ignore[attr-defined]
    module.sessions = sessions  # type: ignore[attr-defined]
    return module


def test_connect_reports_an_unreachable_robot(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "qi", _fake_qi(FakeMotion(), refuse=True))
    with pytest.raises(ConnectionError, match=r"NAOqi at tcp://10.0.0.2:9559: Connection refused"):
        connect("tcp://10.0.0.2:9559")


# -- the simulated link and the control loop ------------------------------------------------


def test_simulated_link_holds_and_integrates_the_last_command() -> None:
    clock = SimulatedClock()
    link = SimulatedLink(start=(0.0, 0.0), clock=clock)
    link.send_velocity(0.5, 0.0)
    clock.sleep(0.25)  # within the timeout
    s = link.read_state()
    # 1 m/s² up to 0.25 m/s after 0.25 s: x = ½·1·0.25² (the model's acceleration limit).
    assert s.position == pytest.approx((0.03125, 0.0), abs=1e-9)
    assert s.velocity == pytest.approx((0.25, 0.0), abs=1e-9)
    link.stop()
    clock.sleep(1.0)
    assert link.true_state.velocity == pytest.approx((0.0, 0.0), abs=1e-12)
    with pytest.raises(ValueError, match="no yaw control"):
        link.send_velocity(0.1, 0.0, 0.3)
    with pytest.raises(ValueError, match="holonomic base"):
        SimulatedLink("unicycle", clock=clock)


def test_simulated_state_feeds_robot_state_checks() -> None:
    # A RobotState from the link is the navigation module's own type.
    clock = SimulatedClock()
    link = SimulatedLink(start=robot_state((1.0, 2.0), heading=0.5), clock=clock)
    s = link.read_state()
    assert s.position == (1.0, 2.0) and s.heading == pytest.approx(0.5)
