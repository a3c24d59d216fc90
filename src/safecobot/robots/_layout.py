"""Column layout of :attr:`RobotModel.packed`, the (n, COLS) float64 array the kernels read.

One contiguous array per model keeps Numba's call overhead low (one array argument instead of
six) and lets kernels read per-link constants that are computed once, when the model is built.
Numba treats these module-level integers as compile-time constants.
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
# Half of L_i in frame i: 0.5 (tr(I_i) E - 2 I_i) (thesis eq. 5.14), for the Christoffel kernels.
HLXX, HLXY, HLXZ, HLYY, HLYZ, HLZZ = 16, 17, 18, 19, 20, 21
# Inertia about the frame-i origin, frame i (for the local-frame CRBA): I_c + m([c]x^T [c]x).
OXX, OXY, OXZ, OYY, OYZ, OZZ = 22, 23, 24, 25, 26, 27
MCX, MCY, MCZ = 28, 29, 30  # first mass moment m_i c_i [kg m]
# Inertia about the COM split as I = lmin E + Q Q^T (Q: 3x2, columns sqrt(l_k - lmin) v_k for the
# two larger principal moments), so R I R^T costs 30 instead of 45 multiplications (GDAHJ).
LMIN = 31
Q00, Q01, Q10, Q11, Q20, Q21 = 32, 33, 34, 35, 36, 37
COLS = 40
