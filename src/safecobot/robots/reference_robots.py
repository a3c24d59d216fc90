"""Robots from the thesis author's reference test set-ups, for reproducing published comparisons.

Provenance
----------
* :func:`christoffel_5dof`: the 5-DoF test robot ``robotStructure_5DOF.mat`` of the author's
  ``recursiveChristoffelSymbols`` repository (thesis sec. 5.2.4, Table 5.2), made by its
  ``generateRandomRobot.m``: DH alfa, a, d and the COMs from U[0, 1], masses ``|rand|``,
  inertias ``R^T diag(|rand|) R`` with ``R = rotx*roty*rotz(rand)``. The numbers are MATLAB's
  default-seed random stream, transcribed to 16 digits from that ``.mat`` file, inertia columns
  in the order xx yy zz xy xz yz.
"""

from __future__ import annotations

import numpy as np

from .inertia import repair_triangle
from .model import RobotModel

# Link rows 1..5 of the §3 table: alfa [rad], a [m], d [m], mass [kg], COM in frame i [m].
_ALPHA5 = np.array([0.8147236863931789, 0.9057919370756192, 0.1269868162935061, 0.9133758561390194, 0.6323592462254095])
_A5 = np.array([0.0975404049994095, 0.2784982188670484, 0.5468815192049838, 0.9575068354342976, 0.9648885351992765])
_D5 = np.array([0.1576130816775483, 0.9705927817606157, 0.9571669482429456, 0.4853756487228412, 0.8002804688888001])
_MASS5 = np.array([0.7060460880196088, 0.0318328463774207, 0.27692298496089, 0.0461713906311539, 0.0971317812358475])
_COM5 = np.array(
    [
        [0.1418863386272153, 0.421761282626275, 0.9157355251890671],
        [0.7922073295595544, 0.959492426392903, 0.6557406991565868],
        [0.0357116785741896, 0.8491293058687771, 0.9339932477575505],
        [0.6787351548577735, 0.7577401305783334, 0.7431324681249162],
        [0.3922270195341682, 0.6554778901775566, 0.1711866878115618],
    ]
)
#: The table's inertia columns, per link: xx yy zz xy xz yz [kg m^2] about the COM, frame i.
CHRISTOFFEL_5DOF_INERTIA_COLUMNS = np.array(
    [
        [
            0.5360853148313917,
            0.3672695133522693,
            0.5200576608140012,
            -0.2222917910358431,
            0.3889400114724212,
            0.0353186291599851,
        ],
        [
            0.4110728268153354,
            0.386594173864777,
            0.3245562003733969,
            0.0845815951394569,
            -0.1004991716838776,
            0.0867660217908042,
        ],
        [
            0.5563345282826012,
            0.5550804661801703,
            0.4994107633633225,
            0.1153269980072407,
            -0.1458434110642173,
            0.1248282639606506,
        ],
        [
            0.8116616325462668,
            0.4895182623451257,
            0.5842175412705992,
            -0.2576107247940059,
            0.058005506394575,
            0.0126595836381075,
        ],
        [
            0.6688207599645809,
            0.7206047297608537,
            0.7065115371321923,
            -0.0179815051747478,
            -0.1735938332865276,
            0.0766229831311576,
        ],
    ]
)
CHRISTOFFEL_5DOF_INERTIA_COLUMNS.flags.writeable = False


def _tensor_xx_yy_zz_xy_xz_yz(row: np.ndarray) -> np.ndarray:
    xx, yy, zz, xy, xz, yz = row
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


#: The published tensors (3, 3) per link, exactly as in the table.
CHRISTOFFEL_5DOF_PUBLISHED_INERTIA = np.array([_tensor_xx_yy_zz_xy_xz_yz(r) for r in CHRISTOFFEL_5DOF_INERTIA_COLUMNS])
CHRISTOFFEL_5DOF_PUBLISHED_INERTIA.flags.writeable = False


def christoffel_5dof() -> RobotModel:
    """The thesis' 5-DoF Christoffel test robot (Table 5.2), from the reference repository's data.

    DH parameters, masses and COMs are the published values to the last digit. The generator drew
    the principal moments independently from U[0, 1], so links 1 and 4 violate the triangle
    inequality (l1 + l2 >= l3 fails by 0.48 and 0.034 kg m^2): no rigid body has those tensors,
    and :class:`RobotModel` rejects them. For those two links the nearest trace-preserving tensor
    with the same principal axes is used (:func:`repair_triangle`); links 2, 3 and 5 are unchanged.
    The published tensors stay available in ``CHRISTOFFEL_5DOF_PUBLISHED_INERTIA``. Christoffel
    symbols are linear in the inertias, so the repair changes the numbers, not the comparison.

    Returns
    -------
    RobotModel
        Named ``"christoffel5dof"``; joint limits are the generic -pi..pi.
    """
    inertia = np.array([repair_triangle(I) for I in CHRISTOFFEL_5DOF_PUBLISHED_INERTIA])
    return RobotModel.from_dh(_ALPHA5, _A5, _D5, _MASS5, _COM5, inertia, name="christoffel5dof")
