"""Robots from the thesis author's reference test set-ups, for reproducing published comparisons.

Provenance
----------
* :func:`christoffel_5dof`: the 5-DoF test robot ``robotStructure_5DOF.mat`` of the author's
  ``recursiveChristoffelSymbols`` repository (thesis sec. 5.2.4, Table 5.2), made by its
  ``generateRandomRobot.m``: DH alfa, a, d and the COMs from U[0, 1], masses ``|rand|``,
  inertias ``R^T diag(|rand|) R`` with ``R = rotx*roty*rotz(rand)``. The numbers are MATLAB's
  default-seed random stream, transcribed to 16 digits in the project notes
  (``specs/reference-implementations.md`` §3), inertia columns in the order xx yy zz xy xz yz.
"""

from __future__ import annotations

import numpy as np

from .inertia import repair_triangle
from .model import RobotModel

# Link rows 1..5 of the §3 table: alfa [rad], a [m], d [m], mass [kg], COM in frame i [m].
_ALPHA5 = np.array([.8147236863931789, .9057919370756192, .1269868162935061, .9133758561390194, .6323592462254095])
_A5 = np.array([.0975404049994095, .2784982188670484, .5468815192049838, .9575068354342976, .9648885351992765])
_D5 = np.array([.1576130816775483, .9705927817606157, .9571669482429456, .4853756487228412, .8002804688888001])
_MASS5 = np.array([.7060460880196088, .0318328463774207, .27692298496089, .0461713906311539, .0971317812358475])
_COM5 = np.array([
    [.1418863386272153, .421761282626275, .9157355251890671],
    [.7922073295595544, .959492426392903, .6557406991565868],
    [.0357116785741896, .8491293058687771, .9339932477575505],
    [.6787351548577735, .7577401305783334, .7431324681249162],
    [.3922270195341682, .6554778901775566, .1711866878115618],
])
#: The table's inertia columns, per link: xx yy zz xy xz yz [kg m^2] about the COM, frame i.
CHRISTOFFEL_5DOF_INERTIA_COLUMNS = np.array([
    [.5360853148313917, .3672695133522693, .5200576608140012, -.2222917910358431, .3889400114724212, .0353186291599851],
    [.4110728268153354, .386594173864777, .3245562003733969, .0845815951394569, -.1004991716838776, .0867660217908042],
    [.5563345282826012, .5550804661801703, .4994107633633225, .1153269980072407, -.1458434110642173, .1248282639606506],
    [.8116616325462668, .4895182623451257, .5842175412705992, -.2576107247940059, .058005506394575, .0126595836381075],
    [.6688207599645809, .7206047297608537, .7065115371321923, -.0179815051747478, -.1735938332865276, .0766229831311576],
])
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
