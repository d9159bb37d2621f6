"""Robot links: the backend between the Navigator and a robot's base, built to keep people safe.

A link reads the robot's state in the world frame W and takes world-frame velocity commands,
turning them into the robot's own frame inside. Whatever goes wrong, the robot stops:

- a **watchdog**: no fresh command within ``command_timeout`` [s] → stop;
- a **dropped link**: any call to the robot that raises → stop (best effort);
- a **non-finite command** → ``ValueError`` and stop;
- leaving a ``with`` block, normally or by an exception → stop.

The first three latch: the link is ``stopped`` and refuses commands (:class:`RobotLinkError`)
until :meth:`RobotLink.reset`. The watchdog is a :meth:`RobotLink.check` that the control loop
calls every cycle (and every call into the link makes), plus an optional background thread
(:meth:`RobotLink.start_watchdog`) for a loop that hangs; its clock is injectable, so it is tested
without sleeping.

Backends: :class:`PepperLink` (SoftBank Pepper over NAOqi through the optional ``qi`` package;
:func:`connect` opens one from a URL) and :class:`SimulatedLink` (a :func:`make_robot` model
integrated in time, to run the loop without hardware). :func:`run_navigation` is the control
loop: tracker → robot state → :meth:`Navigator.step` → command, every ``period``.

The package's modules: :mod:`~emonav.robot_link.link` (:class:`RobotLinkError`, the
:class:`RobotLink` base class and its watchdog), :mod:`~emonav.robot_link.pepper`
(:class:`PepperLink`, :func:`connect`), :mod:`~emonav.robot_link.simulated`
(:class:`SimulatedClock`, :class:`SimulatedLink`) and :mod:`~emonav.robot_link.loop`
(:func:`run_navigation`, :class:`LoopOptions`, :class:`NavigationSummary`). Import from
``emonav.robot_link``.

>>> from emonav.navigation import Navigator
>>> from emonav.robot_link import LoopOptions, SimulatedClock, SimulatedLink, run_navigation
>>> clock = SimulatedClock()
>>> nav = Navigator("holonomic")
>>> with SimulatedLink(start=(0.0, 0.0), clock=clock) as link:
...     summary = run_navigation(link, nav, lambda t: ([7], [[3.0, 1.5]]), (6.0, 0.0),
...                              LoopOptions(clock=clock, sleep=clock.sleep))
>>> summary.reached, summary.reason
(True, 'goal')
"""

from __future__ import annotations

from emonav.robot_link.link import Clock as Clock
from emonav.robot_link.link import RobotLink, RobotLinkError
from emonav.robot_link.loop import LoopOptions, NavigationSummary, run_navigation
from emonav.robot_link.pepper import (
    PEPPER_MAX_SPEED,
    PEPPER_MAX_YAW_RATE,
    PepperLink,
    QiSession,
    connect,
)
from emonav.robot_link.simulated import SimulatedClock, SimulatedLink

__all__ = [
    "PEPPER_MAX_SPEED",
    "PEPPER_MAX_YAW_RATE",
    "LoopOptions",
    "NavigationSummary",
    "PepperLink",
    "QiSession",
    "RobotLink",
    "RobotLinkError",
    "SimulatedClock",
    "SimulatedLink",
    "connect",
    "run_navigation",
]
