"""Column layout of :attr:`RobotModel.packed`, the (n, COLS) float64 array the kernels read.

One contiguous array per model keeps Numba's call overhead low (one array argument instead of
six) and lets kernels read per-link constants that are computed once, when the model is built.
Numba treats these module-level integers as compile-time constants. Its on-disk cache is keyed
on each kernel's own source file only, so after editing this file delete the ``*.nbi``/``*.nbc``
files under ``src/safecobot`` (a fresh clone has none).
"""

ALPHA = 0  # modified DH twist alpha_i [rad]
A = 1  # modified DH length a_i [m]
D = 2  # modified DH offset d_i [m]
CA = 3  # cos(alpha_i)
SA = 4  # sin(alpha_i)
MASS = 5  # m_i [kg]
CX, CY, CZ = 6, 7, 8  # COM c_i in frame i [m]
IXX, IXY, IXZ, IYY, IYZ, IZZ = 9, 10, 11, 12, 13, 14  # inertia about the COM, frame i [kg m^2]
SIGMA = 15  # sum of the masses of links i+1..n [kg] (GDAHJ sigma_k)
# Inertia about the frame-i origin, frame i (for the local-frame CRBA): I_c + m([c]x^T [c]x).
OXX, OXY, OXZ, OYY, OYZ, OZZ = 16, 17, 18, 19, 20, 21
MCX, MCY, MCZ = 22, 23, 24  # first mass moment m_i c_i [kg m]
# Inertia about the COM split as I = lmin E + Q Q^T (Q: 3x2, columns sqrt(l_k - lmin) v_k for the
# two larger principal moments), so R I R^T costs 30 instead of 45 multiplications (GDAHJ, RNEA,
# and half of L_i = tr(I)/2 E - R I R^T for the Christoffel kernels).
LMIN = 25
Q00, Q01, Q10, Q11, Q20, Q21 = 26, 27, 28, 29, 30, 31
COLS = 32


# internal API for other packages' kernels: the column indices of RobotModel.packed
__all__ = [
    "ALPHA",
    "A",
    "D",
    "CA",
    "SA",
    "MASS",
    "CX",
    "CY",
    "CZ",
    "IXX",
    "IXY",
    "IXZ",
    "IYY",
    "IYZ",
    "IZZ",
    "SIGMA",
    "OXX",
    "OXY",
    "OXZ",
    "OYY",
    "OYZ",
    "OZZ",
    "MCX",
    "MCY",
    "MCZ",
    "LMIN",
    "Q00",
    "Q01",
    "Q10",
    "Q11",
    "Q20",
    "Q21",
    "COLS",
]
