"""Minimum-time motion of a palletising transfer, re-planned for each box's payload (thesis sec. 5.2.5).

The same Cartesian line and joint-space transfer are planned time-optimally (TOPP-RA with the
path-projected dynamics of eqs. 5.37/5.50) for three payloads; the heavier the box, the more of the
path is torque-limited and the longer the motion. Pure computation: no twin.

Run: python examples/palletize_plan.py
"""

import time

import numpy as np

import safecobot as sc
from safecobot import planning

robot = sc.robots.iiwa14()
DOWN = np.diag([1.0, -1.0, -1.0])  # TCP z axis pointing down


def pose(p):
    T = np.eye(4)
    T[:3, :3] = DOWN
    T[:3, 3] = p
    return T


# Geometry once: lift the box 20 cm (Cartesian line through IK), then swing it in joint space.
q_pick = sc.kinematics.inverse(
    robot, pose([0.55, -0.3, 0.3]), sc.robots.HOME, restarts=5, nullspace_gain=0.5, q_nominal=sc.robots.HOME
).q
lift = planning.line_path(robot, pose([0.55, -0.3, 0.3]), pose([0.55, -0.3, 0.5]), q_pick)
q_place = lift.waypoints[-1] + np.deg2rad([70, 5, 0, 5, 0, 0, 0])
transfer = planning.JointPath(np.stack([lift.waypoints[-1], q_place]), model=robot)
grids = [planning.sample_path(p, 100) for p in (lift, transfer)]

# The first call loads the compiled kernels from Numba's cache (tens of ms): do it before timing.
planning.time_optimal(robot, grids[0], planning.Limits.for_model(robot, 15.0))

print(f"{'payload':>8} {'lift [s]':>9} {'transfer [s]':>13} {'re-plan [ms]':>13}  active limits of the transfer")
for mass in (0.0, 6.0, 14.0):
    t0 = time.perf_counter()
    loaded = robot.with_payload(mass, [0.0, 0.0, 0.08], mass / 12 * np.diag([0.05, 0.05, 0.03]))  # merged into link 7
    limits = planning.Limits.for_model(loaded, qdd_max=15.0, velocity_fraction=0.9, torque_fraction=0.5)
    plans = [planning.time_optimal(loaded, g, limits) for g in grids]
    ms = 1e3 * (time.perf_counter() - t0)
    names = plans[1].active_names()
    summary = ", ".join(f"{k} x{names.count(k)}" for k in dict.fromkeys(names))
    print(f"{mass:6.1f} kg {plans[0].duration:9.3f} {plans[1].duration:13.3f} {ms:13.2f}  {summary}")

t, q, qd, qdd = plans[1].sample(0.001)  # 1 kHz joint targets for a position-controlled robot
print(
    f"transfer with 14 kg: {len(t)} samples at 1 kHz, peak speed {np.abs(qd).max(axis=0).round(2)} rad/s, "
    f"peak planned |tau|/tau_max {(np.abs(plans[1].tau) / robot.tau_max).max():.2f}"
)
