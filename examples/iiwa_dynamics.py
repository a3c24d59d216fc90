"""Dynamics of an iiwa 14 at the home pose: mass matrix, Christoffel symbols, torques, accelerations.

Run: python examples/iiwa_dynamics.py
"""

import numpy as np

import safecobot as sc

m = sc.robots.iiwa14("media_flange_electric")
q = sc.robots.HOME
qd = np.deg2rad([20, -10, 15, 30, -20, 10, 40])  # rad/s
qdd = np.zeros(7)

M = sc.dynamics.mass_matrix(m, q)  # GDAHJ
G = sc.dynamics.christoffel(m, q)
C = sc.dynamics.coriolis_matrix(m, q, qd)
g = sc.dynamics.gravity_torques(m, q)
tau = sc.dynamics.inverse_dynamics(m, q, qd, qdd)

np.set_printoptions(precision=4, suppress=True)
print("mass matrix diagonal [kg m^2]:", np.diag(M))
print("gravity torques [N m]:        ", g)
print("Coriolis torque C qd [N m]:   ", C @ qd)
print("same from Christoffel symbols:", np.einsum("kij,i,j->k", G, qd, qd))
print("RNEA tau (qdd = 0) [N m]:     ", tau)
Md = sc.dynamics.mass_matrix_derivative(m, q, qd)
print("max |(Mdot - 2C) + (Mdot - 2C)^T| (skew-symmetry):", np.abs(Md - 2 * C + (Md - 2 * C).T).max())

# A 2 kg payload 5 cm beyond the flange: gravity torques grow by its weight's moment.
mp = m.with_payload(2.0, [0.0, 0.0, 0.05], np.diag([2e-3, 2e-3, 1e-3]))
print("extra gravity torque from the payload [N m]:", sc.dynamics.gravity_torques(mp, q) - g)
# Forward dynamics: holding only gravity torques keeps the robot still.
print("qdd under pure gravity compensation:", sc.dynamics.forward_dynamics(m, q, np.zeros(7), g))
