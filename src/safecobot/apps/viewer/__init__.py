"""Web HMI (thesis sec. 4.1.10.4): live 3-D view of the cell, replay of recorded runs, and
programming by demonstration with precision hand-guiding, in one browser page served with viser.

Modules, one concept each:

- :mod:`.scene`: :class:`CellFrame`, what the page shows at one instant, from plain arrays;
- :mod:`.view`: :class:`CellView` draws a CellFrame into a viser scene (the only viser user with the pages);
- :mod:`.replay`: :class:`Replay`, a recording as frames over time; :mod:`.replay_page` its slider page;
- :mod:`.hand`: :class:`VirtualHand`, the operator's push on the twin's handle;
- :mod:`.program`: :class:`Program` of :class:`MoveStep` / :class:`GripperStep`, JSON save/load;
- :mod:`.player`: :class:`ProgramPlayer`, playback through the Robot protocol (twin or KST client);
- :mod:`.teach`: :class:`TeachSession`, teach mode's state and commands (the page and scripts use it), on
  the twin (:func:`twin_teach_session`) or a real iiwa through KST (:func:`kst_teach_session`);
- :mod:`.teach_page`: :class:`TeachPage`, the buttons and the robot thread;
- :mod:`.live`: :class:`LiveScenario`, a running avoidance scenario on the page;
- :mod:`.server`: :func:`open_viewer`, what ``safecobot view`` starts.

Not a certified safety function: see docs/hmi.md. viser is imported only by the page modules,
when a page is opened; ``program``, ``player``, ``teach``, ``scene``, ``replay`` work without it.
"""

from ...control.program import GripperStep, MoveStep, Program, load_program, save_program
from .hand import VirtualHand
from .player import PlayerConfig, ProgramPlayer
from .replay import Replay
from .scene import CellFrame, SafetyZone, capsule_pose, cell_frame
from .teach import JogConfig, TeachSession, kst_teach_session, teach_model, twin_teach_session

__all__ = [
    "VirtualHand",
    "PlayerConfig",
    "ProgramPlayer",
    "GripperStep",
    "MoveStep",
    "Program",
    "load_program",
    "save_program",
    "Replay",
    "CellFrame",
    "SafetyZone",
    "capsule_pose",
    "cell_frame",
    "JogConfig",
    "TeachSession",
    "twin_teach_session",
    "kst_teach_session",
    "teach_model",
]
