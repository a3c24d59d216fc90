"""The whole cell, fast: robot, walking coworker, scanner, IMUs and a 1 kHz accelerometer on the twin.

`TwinRobot(model, coworker=...)` moves the coworker inside the compiled control loop, and
`step(n)` runs n 1 ms cycles under the current command in one call, so a loop that only has
to act when a sensor samples runs tens of times faster than real time. Five simulated seconds;
prints what the sensors saw and the real-time factor.
"""

import time

import numpy as np

import safecobot as sc
from safecobot.sim import (
    Coworker,
    EefAccelerometer,
    ImuSet,
    LaserScanner,
    ScannerConfig,
    Stand,
    TwinRobot,
    Walk,
    scanner_mjcf_part,
)


def main(duration: float = 5.0) -> None:
    model = sc.robots.iiwa14("media_flange_electric")
    walker = Coworker(script=(Walk(((1.2, 1.2), (-1.2, 1.2)), speed=1.0), Stand(2.0, yaw=-np.pi / 2)), seed=1)
    cfg = ScannerConfig()  # 811 beams, 15 Hz, at the table corner
    twin = TwinRobot(model, parts=(scanner_mjcf_part(cfg),), coworker=walker, q0=sc.robots.HOME)
    scanner, imus, acc = LaserScanner(twin.mj, cfg, seed=1), ImuSet(twin.mj, seed=1), EefAccelerometer(twin.mj)
    twin.command_joint_velocities([0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # a slow turn of joint 1 [rad/s]

    steps = int(duration / twin.period)
    log = np.empty((steps, twin.mj.nsensordata))  # every cycle's torques, F/T, accelerometer
    echoes, imu_reads, c = [], 0, 0
    wall0 = time.perf_counter()
    while c < steps:
        # cycles until the next 100 Hz IMU sample or the next scan, whichever comes first
        nxt = min(steps, (c // 10 + 1) * 10, c + scanner.cycles_until_due(twin.time(), twin.period))
        twin.step(nxt - c, sensor_log=log[c:nxt])
        c = nxt
        if scanner.is_due(twin.time()):
            echoes.append(int(scanner.scan(twin.data).valid.sum()))
        if imus.is_due(twin.time()):
            imus.read(twin.data)
            imu_reads += 1
    wall = time.perf_counter() - wall0
    t_acc, a_meas, _ = acc.read_log(twin.period * np.arange(1, steps + 1), log)

    print(f"{duration:g} s simulated in {wall:.2f} s: {duration / wall:.0f}x real time")
    print(f"joint 1 turned to {twin.joint_positions()[0]:+.3f} rad (commanded 0.1 rad/s from {sc.robots.HOME[0]:+.3f})")
    print(
        f"{len(echoes)} scans, {min(echoes)}-{max(echoes)} echoes each; {imu_reads} IMU samples; "
        f"{t_acc.size} accelerometer samples, |a| = {np.linalg.norm(a_meas, axis=1).mean():.2f} m/s^2 on average"
    )
    tau = log[:, twin.mj.sensor("tau2").adr[0]]
    print(f"joint 2 torque over the run: {tau.min():.1f} .. {tau.max():.1f} N m (it carries the arm)")


if __name__ == "__main__":
    main()
