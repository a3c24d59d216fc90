"""KUKA LBR iiwa 7 R800 and 14 R820 models.

Provenance of every number
--------------------------
* **Modified DH** (alpha, a, d): KUKA Sunrise Toolbox (KST) ``constDhDataOf7R800.m`` /
  ``constDhDataOf14R820.m``, from KUKA's media-flange manual. d7 = 0.126 m puts frame 7 on the
  robot's own flange; a media flange adds its height through :attr:`RobotModel.flange`.
* **Flange heights**: KST ``KST.m`` (electric / pneumatic / IO-pneumatic media flange 0.035 m,
  touch-pneumatic 0.061 m, none 0 m).
* **14 R820 inertial data**: Stürz, Affolter & Smith, "Parameter identification of the KUKA LBR
  iiwa robot including constraints on physical feasibility", IFAC-PapersOnLine 50(1), 2017, as
  transcribed in KST ``constInertialDataOf14R820.m``.
* **7 R800 inertial data**: Hayat, Abhishek & Saha (CAD-based), as transcribed in KST
  ``constInertialDataOf7R800.m`` with its argument order (ixx, iyy, izz, ixy, iyz, ixz). KST's
  array version of this file is broken (``j=1`` repeated: links 2-7 zero, link 1 holds link 7's
  tensor); here the per-link table is used instead.
* **Link-7 COM**: both studies give it relative to the wrist frame (axes 6/7 intersection); as in
  KST's class, it is shifted by -d7 to frame 7 (the robot flange).
* **Triangle inequality**: 14 R820 links 4 and 7 violate it by 0.58 % and 0.52 %, 7 R800 link 2 by
  29 % (the published tensors cannot belong to any rigid body). Those tensors are replaced by the
  nearest trace-preserving tensor with the same principal axes (:func:`repair_triangle`); the
  originals are kept in ``IIWA14_PUBLISHED_INERTIA`` / ``IIWA7_PUBLISHED_INERTIA``.
* **Limits**: KUKA data sheets. Positions +-170/120/170/120/170/120/175 deg for both. 14 R820:
  torques 320/320/176/176/110/40/40 N m, speeds 85/85/100/75/130/135/135 deg/s. 7 R800: torques
  176/176/110/110/110/40/40 N m, speeds 98/98/100/130/140/180/180 deg/s.
* **Body capsules**: the thesis' three capsules (upper arm, forearm, wrist + tool; Fig. 3.18) plus
  the base column. Radii are conservative envelopes of the iiwa's outer shell chosen here
  (0.10/0.09/0.08/0.075 m), not KUKA data: check them against your robot and tool.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputValueError
from .inertia import repair_triangle
from .model import Capsule, RobotModel

#: Media-flange heights added to d7 [m] (KST ``KST.m``). KST's German names are accepted too.
FLANGE_HEIGHTS = {
    "none": 0.0,
    "media_flange_electric": 0.035,
    "media_flange_pneumatic": 0.035,
    "media_flange_io_pneumatic": 0.035,
    "media_flange_touch_pneumatic": 0.061,
}
_FLANGE_ALIASES = {
    "medien_flansch_elektrisch": "media_flange_electric",
    "medien_flansch_pneumatisch": "media_flange_pneumatic",
    "medien_flansch_io_pneumatisch": "media_flange_io_pneumatic",
    "medien_flansch_touch_pneumatisch": "media_flange_touch_pneumatic",
}

_ALPHA = np.array([0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2])
_D7 = 0.126  # frame 7 at the robot flange [m]
_Q_LIMIT = np.deg2rad([170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0])

#: Home pose used by the KST server and the thesis' tests [rad].
HOME = np.deg2rad([0.0, 20.0, 0.0, -70.0, 0.0, 90.0, 0.0])


def _tensor(ixx, ixy, ixz, iyy, iyz, izz) -> np.ndarray:
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


# 14 R820 (Stürz et al. 2017): mass [kg], COM [m], (ixx, ixy, ixz, iyy, iyz, izz) [kg m^2].
_MASS14 = np.array([3.9781, 4.50275, 2.4552, 2.61155, 3.41, 3.38795, 0.35432])
_COM14 = np.array(
    [
        [-0.00351, 0.00016, -0.03139],
        [-0.00767, 0.16669, -0.00355],
        [-0.00225, -0.03492, -0.02652],
        [0.0002, -0.05268, 0.03818],
        [0.0005, -0.00237, -0.21134],
        [0.00049, 0.02019, -0.0275],
        [-0.03466, -0.02324, 0.07138],  # relative to the wrist frame; shifted below
    ]
)
IIWA14_PUBLISHED_INERTIA = np.array(
    [
        _tensor(0.00455, 0.0, 0.0, 0.00454, 0.00001, 0.00029),
        _tensor(0.00032, 0.0, 0.0, 0.0001, 0.0, 0.00042),
        _tensor(0.00223, -0.00005, 0.00007, 0.00219, 0.00007, 0.00073),
        _tensor(0.03844, 0.00088, -0.00112, 0.01144, -0.00111, 0.04988),
        _tensor(0.00277, -0.00001, 0.00001, 0.00284, 0.0, 0.00012),
        _tensor(0.0005, -0.00005, -0.00003, 0.00281, -0.00004, 0.00232),
        _tensor(0.00795, 0.00022, -0.00029, 0.01089, -0.00029, 0.00294),
    ]
)
IIWA14_PUBLISHED_INERTIA.flags.writeable = False

#: Viscous [N m s/rad] and static [N m] joint friction of the 14 R820 (KST class data).
IIWA14_FRICTION_VISCOUS = np.array([0.24150, 0.37328, 0.11025, 0.1, 0.1, 0.12484, 0.1])
IIWA14_FRICTION_STATIC = np.array([0.31909, 0.18130, 0.07302, 0.17671, 0.03463, 0.13391, 0.08710])


def _tensor7(ixx, iyy, izz, ixy, iyz, ixz) -> np.ndarray:  # KST 7R800 argument order
    return _tensor(ixx, ixy, ixz, iyy, iyz, izz)


# 7 R800 (Hayat, Abhishek & Saha, CAD-based).
_MASS7 = np.array([3.4525, 3.4821, 4.05623, 3.4822, 2.1633, 2.3466, 3.129])
_COM7 = np.array(
    [
        [0.0, 0.06949, -0.03423],
        [-0.03441, 0.0, 0.06733],
        [-0.02, -0.089, -0.02906],
        [0.0, -0.034412, 0.067329],
        [0.0, 0.14, -0.02137],
        [1e-6, 0.000485, 0.002115],
        [2.37e-5, 0.063866, 0.01464],  # relative to the wrist frame; shifted below
    ]
)
IIWA7_PUBLISHED_INERTIA = np.array(
    [
        _tensor7(0.02183, 0.007703, 0.02083, -1.1785e-8, -0.003887, -8.01381e-9),
        _tensor7(0.007703, 0.02179, 0.00779, -4.1482e-8, -4.7255e-8, -0.003626),
        _tensor7(0.03204, 0.00972, 0.03042, -1.6251e-8, 0.006227, 4.9393e-8),
        _tensor7(0.02178, 0.02075, 0.007785, 8.3438e-8, -0.003625, 5.6097e-8),
        _tensor7(0.01287, 0.005708, 0.01112, 4.6669e-8, -0.003946, 6.2225e-8),
        _tensor7(0.006509, 0.006259, 0.004527, 2.6398e-8, 0.00031891, 7.07101e-9),
        _tensor7(0.01464, 0.01465, 0.002872, 0.0005912, 1.35593e-5, -2.55604e-6),
    ]
)
IIWA7_PUBLISHED_INERTIA.flags.writeable = False


def _flange_height(flange: str) -> float:
    key = _FLANGE_ALIASES.get(flange.lower(), flange.lower())
    if key not in FLANGE_HEIGHTS:
        allowed = ", ".join(sorted(FLANGE_HEIGHTS) + sorted(_FLANGE_ALIASES))
        raise InputValueError(f"unknown flange {flange!r}; allowed: {allowed}")
    return FLANGE_HEIGHTS[key]


def iiwa_capsules(d: np.ndarray, tcp_offset: np.ndarray) -> tuple[Capsule, ...]:
    """Base column, upper arm, forearm and wrist+tool capsules of an iiwa with DH offsets ``d``.

    Frame origins on the iiwa: shoulder p1 = p2 (height d1), elbow p3 = p4, wrist p5 = p6; in
    frame 2 the elbow is at (0, -d3, 0), in frame 4 the wrist at (0, d5, 0), in frame 7 the wrist
    at (0, 0, -d7). ``tcp_offset`` (4, 4) is frame 7 -> TCP.
    """
    tip = tcp_offset[:3, 3]
    return (
        Capsule(1, np.array([0.0, 0.0, -d[0]]), np.zeros(3), 0.10, "base"),
        Capsule(2, np.zeros(3), np.array([0.0, -d[2], 0.0]), 0.09, "upper_arm"),
        Capsule(4, np.zeros(3), np.array([0.0, d[4], 0.0]), 0.08, "forearm"),
        Capsule(7, np.array([0.0, 0.0, -d[6]]), tip, 0.075, "wrist_tool"),
    )


def _build(name, d123, mass, com, published, tau, qd_deg, flange, tool) -> RobotModel:
    d = np.array([d123[0], 0.0, d123[1], 0.0, d123[2], 0.0, _D7])
    com = com.copy()
    com[6, 2] -= _D7  # wrist frame -> frame 7 (KST class adjustment)
    inertia = np.array([repair_triangle(I) for I in published])
    flange_T = np.eye(4)
    flange_T[2, 3] = _flange_height(flange)
    tool_T = np.eye(4) if tool is None else np.asarray(tool, dtype=float)
    model = RobotModel.from_dh(
        _ALPHA,
        np.zeros(7),
        d,
        mass,
        com,
        inertia,
        q_min=-_Q_LIMIT,
        q_max=_Q_LIMIT,
        qd_max=np.deg2rad(qd_deg),
        tau_max=np.asarray(tau, float),
        flange=flange_T,
        tool=tool_T,
        capsules=(),
        name=name,
    )
    return model.with_tool(model.tool, capsules=iiwa_capsules(d, model.tcp_offset))


def iiwa14(flange: str = "none", tool=None) -> RobotModel:
    """KUKA LBR iiwa 14 R820.

    Parameters
    ----------
    flange : str
        One of :data:`FLANGE_HEIGHTS` (or KST's German name); adds its height along z7.
    tool : array_like, shape (4, 4), optional
        Flange -> TCP transform; identity by default.
    """
    return _build(
        "iiwa14",
        (0.36, 0.42, 0.40),
        _MASS14,
        _COM14,
        IIWA14_PUBLISHED_INERTIA,
        (320, 320, 176, 176, 110, 40, 40),
        (85, 85, 100, 75, 130, 135, 135),
        flange,
        tool,
    )


def iiwa7(flange: str = "none", tool=None) -> RobotModel:
    """KUKA LBR iiwa 7 R800 (same arguments as :func:`iiwa14`)."""
    return _build(
        "iiwa7",
        (0.34, 0.40, 0.40),
        _MASS7,
        _COM7,
        IIWA7_PUBLISHED_INERTIA,
        (176, 176, 110, 110, 110, 40, 40),
        (98, 98, 100, 130, 140, 180, 180),
        flange,
        tool,
    )
