"""The coworker, the scanner and the IMUs together in one cell agree with each other's ground truth."""

import numpy as np

import safecobot as sc
from safecobot.kinematics import matrix_from_quaternion_wxyz
from safecobot.sim import Coworker, ImuConfig, ImuSet, LaserScanner, ScannerConfig, Stand, TwinRobot, scanner_mjcf_part


def _cell(script):
    cw = Coworker(script=script, seed=1, sway=0.0, start=(1.2, 1.0, np.pi))
    cfg = ScannerConfig(range_noise_std=0.0)
    twin = TwinRobot(
        sc.robots.iiwa14(), parts=(cw.mjcf_part(), scanner_mjcf_part(cfg)), hooks=(cw.apply,), q0=sc.robots.HOME
    )
    twin.command_joint_positions(sc.robots.HOME)
    for _ in range(20):
        twin.step()
    return cw, cfg, twin


def test_imus_sit_on_the_coworker_segments():
    cw, _, twin = _cell((Stand(1.0),))
    reading = ImuSet(twin.mj, ImuConfig(noise_std=0.0, yaw_random_walk=0.0)).read(twin.data)
    frames = cw.frames(twin.time())  # (7, 3, 3) segment frames in the world (= base axes)
    for k in range(5):  # chest, upper/fore arm left, upper/fore arm right: capsules 0..4
        R = matrix_from_quaternion_wxyz(reading.segment_quat_wxyz[k])
        np.testing.assert_allclose(R, frames[k], atol=1e-9)


def test_scanner_echoes_lie_on_the_coworker_legs():
    cw, cfg, twin = _cell((Stand(1.0),))
    scan = LaserScanner(twin.mj, cfg).scan(twin.data)
    legs = [twin.mj.geom(g).id for g in range(twin.mj.ngeom) if twin.mj.geom(g).name.startswith("human_leg")]
    on_legs = np.isin(scan.hit_geom, legs)
    assert on_legs.sum() >= 4  # both legs are seen from the corner scanner
    start, end, radius = cw.capsules(twin.time())
    angles = cfg.yaw + cfg.beam_angles()
    p = np.asarray(cfg.position)
    pts = p[:2] + scan.ranges[on_legs, None] * np.column_stack([np.cos(angles[on_legs]), np.sin(angles[on_legs])])
    # every echo lies on the surface of one of the two leg capsules (vertical at scanner height)
    axes = [0.5 * (start[k, :2] + end[k, :2]) for k in (5, 6)]
    gap = np.min([np.abs(np.linalg.norm(pts - a, axis=1) - radius[k]) for a, k in zip(axes, (5, 6))], axis=0)
    assert gap.max() < 1e-6
