"""A scripted coworker walks around the robot table, reaches over it and holds a forearm out.

Prints the torso, left wrist and leg positions over time, then drives the coworker's mocap bodies
in the MuJoCo cell at 1 kHz for the whole script and prints where the left forearm IMU ended. No GUI.
"""

import math

import mujoco
import numpy as np

import safecobot as sc
from safecobot.perception import body_dimensions
from safecobot.sim.coworker import Coworker, HoldForearmOut, LowerArm, Reach, Stand, Walk
from safecobot.sim.mjcf import load_cell

script = [
    Walk([(1.2, 1.2), (-1.2, 1.2)], speed=1.2),  # around the table corner, 0.6 m clear of its edge
    Stand(1.0, yaw=-math.pi / 2),  # turn to face the table
    Reach("left", (-0.75, 0.9, 1.2), 1.5),  # reach towards the table edge
    HoldForearmOut("right", 1.5),  # a static obstacle for the robot
    LowerArm("left", 1.0),
]
cw = Coworker(body_dimensions(50, "male"), script, seed=42)
print(f"coworker: {cw.dimensions.label}, script {cw.duration:.2f} s, bodies {', '.join(cw.body_names)}")
print("   t [s]   torso xy [m]      left wrist xyz [m]        ankles L / R xy [m]")
for t in np.arange(0.0, cw.duration + 0.01, 0.5):
    s, e, r = cw.capsules(t)
    print(
        f"  {t:5.2f}   ({s[0, 0]:+.3f}, {s[0, 1]:+.3f})  ({e[2, 0]:+.3f}, {e[2, 1]:+.3f}, {e[2, 2]:+.3f})"
        f"   ({s[5, 0]:+.3f}, {s[5, 1]:+.3f}) / ({s[6, 0]:+.3f}, {s[6, 1]:+.3f})"
    )

mj, d = load_cell(sc.robots.iiwa14(), parts=(cw.mjcf_part(),))
steps = int(cw.duration * 1000)
for i in range(steps):  # 1 kHz, mocap bodies follow the script
    cw.apply(d, i * 1e-3)
    mujoco.mj_forward(mj, d)
wrist = d.site_xpos[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, "imu_forearm_left")]
print(f"after {steps} steps: left forearm IMU site at {np.round(wrist, 3).tolist()} m")
