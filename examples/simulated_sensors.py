"""Simulated sensors of the cell: a TiM5xx-like scan of a coworker's legs and five IMU quaternions.

A stand-in coworker (mocap capsules: two legs, torso, arms carrying the IMU sites) stands in
front of the scanner at the (+x, +y) table corner; the scanner sees the legs, not the robot.
Runs in a few seconds.
"""

import math

import mujoco
import numpy as np

import safecobot as sc
from safecobot.sim.imus import ImuConfig, ImuSet
from safecobot.sim.mjcf import MjcfPart, load_cell
from safecobot.sim.scanner import LaserScanner, ScannerConfig, scanner_mjcf_part


def coworker(x: float, y: float) -> MjcfPart:
    """A crude coworker at (x, y): legs 0.2 m apart, upright torso, arms hanging, forearms forward."""
    s = math.sqrt(0.5)
    down, fwd = "0 1 0 0", f"{s} 0 {s} 0"  # body z pointing down / along +x
    parts = [
        f'<body name="human_leg_left" mocap="true" pos="{x} {y + 0.1} 0.45">'
        '<geom name="human_leg_left" type="capsule" size="0.065 0.4" contype="0" conaffinity="0"/></body>',
        f'<body name="human_leg_right" mocap="true" pos="{x} {y - 0.1} 0.45">'
        '<geom name="human_leg_right" type="capsule" size="0.065 0.4" contype="0" conaffinity="0"/></body>',
        f'<body name="human_torso" mocap="true" pos="{x} {y} 1.25">'
        '<geom type="capsule" size="0.16 0.3" contype="0" conaffinity="0"/>'
        '<site name="imu_chest" pos="0.16 0 0.15" size="0.02"/></body>',
    ]
    for side, sy in (("left", 1), ("right", -1)):
        parts.append(
            f'<body name="human_upper_arm_{side}" mocap="true" pos="{x} {y + sy * 0.22} 1.4" quat="{down}">'
            '<geom type="capsule" size="0.05 0.14" contype="0" conaffinity="0"/>'
            f'<site name="imu_upper_arm_{side}" size="0.02"/></body>'
        )
        parts.append(
            f'<body name="human_forearm_{side}" mocap="true" pos="{x + 0.13} {y + sy * 0.22} 1.22" '
            f'quat="{fwd}"><geom type="capsule" size="0.04 0.12" contype="0" conaffinity="0"/>'
            f'<site name="imu_forearm_{side}" size="0.02"/></body>'
        )
    return MjcfPart(worldbody="".join(parts))


def main() -> None:
    cfg = ScannerConfig(n_beams=811)  # TiM561/571: 0.333 deg, 270 deg, 15 Hz
    human_xy = np.array(cfg.position[:2]) + 1.6 * np.array([math.cos(cfg.yaw), math.sin(cfg.yaw)])
    mj, d = load_cell(sc.robots.iiwa14(), parts=(coworker(*human_xy), scanner_mjcf_part(cfg)))
    d.qpos[:] = sc.robots.HOME
    d.ctrl[:] = sc.robots.HOME
    mujoco.mj_forward(mj, d)

    scanner = LaserScanner(mj, cfg, seed=1)
    imus = ImuSet(mj, ImuConfig(), seed=1)
    scans, reading = [], None
    for _ in range(1000):  # 1 s at 1 kHz
        if scanner.is_due(d.time):
            scans.append(scanner.scan(d))
        if imus.is_due(d.time):
            reading = imus.read(d)
        mujoco.mj_step(mj, d)

    scan = scans[-1]
    hit = scan.valid
    print(
        f"{len(scans)} scans in 1 s ({scanner.n_beams} beams, {math.degrees(scan.angles[1] - scan.angles[0]):.3f} deg)"
    )
    print(f"last scan at t = {scan.time:.3f} s: {hit.sum()} echoes, {(~hit).sum()} beams read 0 (no echo)")
    for name in sorted(set(scan.hit_names) - {""}):
        m = np.array([n == name for n in scan.hit_names]) & hit
        k = np.flatnonzero(m)[np.argmin(scan.ranges[m])]
        print(
            f"  {name:16s} {m.sum():3d} echoes, nearest {scan.ranges[k]:.3f} m"
            f" at {math.degrees(scan.angles[k]):+.1f} deg"
            f" (true {scan.true_ranges[k]:.3f} m)"
        )
    err = scan.ranges[hit] - scan.true_ranges[hit]
    print(f"  range error: mean {err.mean() * 1e3:+.1f} mm, std {err.std() * 1e3:.1f} mm")
    print(f"  robot geoms seen: {sum(n.startswith('robot_') for n in scan.hit_names)}")
    print(f"IMU quaternions (w, x, y, z) in their reference frames at t = {reading.time:.2f} s:")
    for name, q, qt in zip(reading.names, reading.quat_wxyz, reading.true_quat_wxyz):
        err = 2 * math.degrees(math.acos(min(1.0, abs(float(q @ qt)))))
        print(f"  {name:16s} [{q[0]:+.4f} {q[1]:+.4f} {q[2]:+.4f} {q[3]:+.4f}]  error {err:.2f} deg")


if __name__ == "__main__":
    main()
