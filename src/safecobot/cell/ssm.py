"""ISO/TS 15066 speed and separation monitoring as a scenario metric (ISO/TS 15066:2016, 5.5.4).

Protective separation distance, constant-speed form with a constant-deceleration stop:

    S_p = v_h (T_r + T_s) + v_r T_r + B + C + Z_d + Z_r,   T_s = v_r / a_stop,   B = v_r^2 / (2 a_stop)

with ``v_h`` the human's speed towards the robot and ``v_r`` the robot's towards the human (both
along the line of minimum distance, clipped at 0), measured from ground truth. The separation
is violated while the true minimum distance is below ``S_p``; ``ssm_violation_s`` adds up that
time. This is a yardstick for the thesis' avoidance, which is not an SSM function itself.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..safety import separation
from ..safety.separation import SeparationMargins


@dataclass(frozen=True)
class SsmParameters:
    """Parameters of the protective separation distance (written into every metrics.json).

    Attributes
    ----------
    reaction_time_s : float
        T_r: sensing and processing up to the stop command (a 15 Hz scan, the filters, a cycle).
    stop_deceleration_mps2 : float
        a_stop: the robot's braking at its closest point [m/s^2] (gives T_s and B).
    intrusion_m : float
        C: how far a body part can reach into the protected zone before it is seen (0.1 m: the
        arms are tracked by IMUs, only the hand beyond the wrist is not).
    human_uncertainty_m : float
        Z_d: the TiM5xx's ±60 mm systematic + 3 x 20 mm statistical error (its data sheet; docs/sensors-sim.md).
    robot_uncertainty_m : float
        Z_r.
    """

    reaction_time_s: float = 0.15
    stop_deceleration_mps2: float = 3.0
    intrusion_m: float = 0.10
    human_uncertainty_m: float = 0.12
    robot_uncertainty_m: float = 0.01

    def as_dict(self) -> dict:
        return asdict(self)


def protective_distance(v_h: np.ndarray, v_r: np.ndarray, p: SsmParameters | None = None) -> np.ndarray:
    """S_p [m] for directed human and robot speeds [m/s] (arrays of the same shape; negatives count as 0):
    :func:`safecobot.safety.separation.protective_distance` with these parameters."""
    p = p or SsmParameters()
    margins = SeparationMargins(p.intrusion_m, p.human_uncertainty_m, p.robot_uncertainty_m)
    return separation.protective_distance(v_h, v_r, p.reaction_time_s, p.stop_deceleration_mps2, margins)


def violation_time(t: np.ndarray, distance: np.ndarray, s_p: np.ndarray) -> float:
    """Total time [s] with ``distance < s_p`` for samples at times t (each sample counts until the next)."""
    t = np.asarray(t, float)
    if t.size < 2:
        return 0.0
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    return float(np.sum(dt[np.asarray(distance) < np.asarray(s_p)]))
