"""The coworker's capsules from the laser scanner and five IMUs on the twin, with a staleness check.

Calibrate the IMUs while the coworker stands at a marked spot, then follow the coworker walking
past the scanner: each 100 ms print the estimated torso and right-wrist positions (robot base
frame) against the twin's ground truth. The scanner is then unplugged for half a second and the
estimate turns stale. Runs in a few seconds.
"""

import math

import numpy as np

import safecobot as sc
from safecobot.perception import body_dimensions
from safecobot.perception.fusion import FusionConfig, HumanPoseEstimator
from safecobot.perception.imu_calibration import calibrate_imus, calibration_pose_orientations
from safecobot.perception.laser import LaserConfig, LaserPipeline
from safecobot.sim import (
    CellLayout,
    Coworker,
    ImuSet,
    LaserScanner,
    ScannerConfig,
    Stand,
    TwinRobot,
    Walk,
    scanner_mjcf_part,
)


def main() -> None:
    dims = body_dimensions(50, "female")
    layout = CellLayout()
    base = layout.robot_base()
    cfg = ScannerConfig.at_table_corner(layout)
    spot = (1.5, 1.0, math.pi)  # the marked calibration spot and heading
    cw = Coworker(dims, (Stand(1.0), Walk(((2.3, 1.9), (1.4, 2.3)), speed=0.9), Stand(1.0)), seed=5, start=spot)
    twin = TwinRobot(sc.robots.iiwa14(), layout, parts=(scanner_mjcf_part(cfg),), coworker=cw, q0=sc.robots.HOME)
    scanner, imus = LaserScanner(twin.mj, cfg, seed=5), ImuSet(twin.mj, seed=5)
    laser = LaserPipeline(
        scanner.angles, LaserConfig(), scanner_in_base=(cfg.position[0] - base[0], cfg.position[1] - base[1], cfg.yaw)
    )

    calib, est = [], None
    unplugged = (cw.duration - 0.8, cw.duration - 0.3)
    while twin.time() < cw.duration - 0.01:
        twin.step(10)  # 10 ms; IMUs at 100 Hz
        t = twin.time()
        if scanner.is_due(t):
            det = laser.process(scanner.scan(twin.data).ranges, t)
            if est is not None and not unplugged[0] <= t < unplugged[1]:
                est.update_laser(det)
        q = imus.read(twin.data).quat_wxyz
        if t < 0.5:  # standing still at the spot: calibration data
            calib.append(q)
            continue
        if est is None:
            cal = calibrate_imus(np.mean(calib, axis=0), calibration_pose_orientations(dims, spot[2]))
            est = HumanPoseEstimator(dims, cal, FusionConfig(floor_z=-layout.table_height))
        est.update_imus(t, q)
        if round(t * 100) % 10 == 0 and t > 0.6:
            pose = est.estimate(t)
            s, e, _ = cw.capsules(t - twin.period)
            if pose.capsules is None:
                print(f"t = {t:4.1f} s  no coworker yet ({', '.join(pose.missing)} missing)")
                continue
            torso_err = np.linalg.norm(pose.capsules.start[0, :2] - (s[0, :2] - base[:2]))
            wrist_err = np.linalg.norm(pose.capsules.end[4] - (e[4] - base))
            flag = "fresh" if pose.fresh else f"STALE ({', '.join(pose.stale)})"
            print(
                f"t = {t:4.1f} s  torso {pose.capsules.start[0, :2].round(3)} m (error {100 * torso_err:4.1f} cm), "
                f"right wrist error {100 * wrist_err:4.1f} cm, speed {np.linalg.norm(pose.velocity_start[0]):.2f} m/s, "
                f"{flag}"
            )


if __name__ == "__main__":
    main()
