"""A NAOqi emulator: Pepper's base, head camera and a replayed crowd served over real libqi
(``qi``), to rehearse :class:`~emonav.robot_link.PepperLink` and ``emonav run`` without the robot
(docs/robot/pepper.md; ``emonav pepper-sim``).

Services: ``ALMotion`` (wakeUp, rest, moveInit, move in FRAME_ROBOT, moveToward, stopMove,
getRobotPosition, getRobotVelocity, getMoveConfig), ``ALVideoDevice`` (subscribeCamera,
getImageRemote → the 12-field ALImage, releaseImage, unsubscribe), ``ALMemory`` (getData,
insertData) and the emulator's own ``EmonavSim`` (truePose, people, getStats, setFault, shutdown).
Modules: :mod:`~emonav.naoqi.base` (:class:`PepperBase`, :class:`MoveConfig`),
:mod:`~emonav.naoqi.camera` (NAOqi's image constants, ``encode``/``decode``,
:class:`HeadCamera`), :mod:`~emonav.naoqi.services` (the services, :class:`Faults`),
:mod:`~emonav.naoqi.server` (:class:`Emulator`, :class:`EmulatorProcess`, ``serve``).
``qi`` is imported only when serving.
"""

from __future__ import annotations

from emonav.naoqi.base import MOVE_CONFIG_RANGES, MoveConfig, PepperBase
from emonav.naoqi.camera import CameraPose, HeadCamera, decode, encode, read_faces
from emonav.naoqi.server import Crowd, Emulator, EmulatorProcess, serve
from emonav.naoqi.services import Faults

__all__ = [
    "MOVE_CONFIG_RANGES",
    "CameraPose",
    "Crowd",
    "Emulator",
    "EmulatorProcess",
    "Faults",
    "HeadCamera",
    "MoveConfig",
    "PepperBase",
    "decode",
    "encode",
    "read_faces",
    "serve",
]
