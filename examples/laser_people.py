"""People from the laser scanner at leg height (thesis sec. 3.2.1) on the digital twin.

A cell with a table and a chair next to the robot table: the scanner first records the empty cell
(the static background: table and chair legs), then a coworker walks past the furniture, stops
side-on (one leg hidden behind the other) and walks on. Every scan goes through
``LaserPipeline.process``; the script prints the detections against the coworker's ground truth
(the torso axis of ``Coworker.capsules``, in the robot base frame). Runs in a few seconds.
"""

import math

import numpy as np

import safecobot as sc
from safecobot.perception.laser import LaserConfig, LaserPipeline
from safecobot.sim import (
    Box,
    CellLayout,
    Coworker,
    LaserScanner,
    ScannerConfig,
    Stand,
    TwinRobot,
    Walk,
    scanner_mjcf_part,
)

SCANNER = ScannerConfig()  # TiM561/571-like: 811 beams, 15 Hz, 20 mm noise, at the table corner


def four_legs(x0, x1, y0, y1, half, height, name):
    """Four square posts (half width ``half``, ``height`` tall) at the corners of [x0, x1] x [y0, y1]."""
    return tuple(
        Box((x, y, 0.5 * height), (half, half, 0.5 * height), f"{name}_{i + 1}")
        for i, (x, y) in enumerate(((x0, y0), (x1, y0), (x0, y1), (x1, y1)))
    )


# a table (7 cm legs) and a chair (4 cm legs), 2-3 m from the scanner
FURNITURE = (
    *four_legs(1.80, 2.40, 2.40, 2.90, 0.035, 0.72, "table_leg"),
    *four_legs(2.60, 3.00, 1.45, 1.85, 0.02, 0.44, "chair_leg"),
)
LAYOUT = CellLayout(obstacles=FURNITURE)


def scans(coworker, duration):
    """(time, ranges, true torso xy in the base frame or None) of every scan over ``duration`` s."""
    twin = TwinRobot(
        sc.robots.iiwa14(), LAYOUT, parts=(scanner_mjcf_part(SCANNER),), coworker=coworker, q0=sc.robots.HOME
    )
    twin.command_joint_positions(sc.robots.HOME)
    scanner = LaserScanner(twin.mj, SCANNER, seed=1)
    base = LAYOUT.robot_base()[:2]
    out = []
    while twin.time() < duration:
        twin.step(max(1, math.ceil((scanner.next_time - twin.time()) / twin.period - 1e-6)))
        scan = scanner.scan(twin.data)
        truth = None
        if coworker is not None:  # the geoms show the pose of one 1 ms step before data.time
            start, end, _ = coworker.capsules(scan.time - twin.period)
            truth = 0.5 * (start[0, :2] + end[0, :2]) - base
        out.append((scan.time, scan.ranges, truth))
    return out, scanner.angles


def main() -> None:
    # the scanner's pose in the robot base frame (eq. 3.20 with a heading); the base is above the world origin
    pose = (SCANNER.position[0] - LAYOUT.robot_base()[0], SCANNER.position[1] - LAYOUT.robot_base()[1], SCANNER.yaw)
    empty, angles = scans(None, 2.0)
    pipe = LaserPipeline(angles, LaserConfig(), scanner_in_base=pose)
    pipe.learn_background(np.array([r for _, r, _ in empty]))
    print(
        f"background learned from {len(empty)} scans of the empty cell "
        f"({np.isfinite(pipe.background.ranges_m).sum()} of {angles.size} beams see a static surface)"
    )

    def at(d, bearing_deg):  # world xy d metres from the scanner at a bearing from its middle beam
        a = SCANNER.yaw + math.radians(bearing_deg)
        return SCANNER.position[0] + d * math.cos(a), SCANNER.position[1] + d * math.sin(a)

    a, b, c = at(2.0, -40.0), at(1.6, 5.0), at(2.0, 45.0)
    heading = math.atan2(b[1] - a[1], b[0] - a[0])
    radial = math.atan2(SCANNER.position[1] - b[1], SCANNER.position[0] - b[0])
    worker = Coworker(
        script=(Walk((b,), speed=1.0), Stand(1.5, yaw=radial + math.pi / 2), Walk((c,), speed=1.0)),
        seed=3,
        start=(a[0], a[1], heading),
    )
    run, _ = scans(worker, worker.duration)
    errors, found = [], 0
    print(
        f"\n{'t [s]':>6} {'people':>6} {'id':>3} {'legs':>4}  {'torso, base frame [m]':>22}  {'truth [m]':>16}  error"
    )
    for i, (t, ranges, truth) in enumerate(run):
        det = pipe.process(ranges, t)
        truth_txt = f"({truth[0]:+.3f}, {truth[1]:+.3f})"
        if det.people:
            p = det.people[0]
            err = float(np.linalg.norm(p.torso_xy - truth))
            errors.append(err)
            found += err < 0.3
            if i % 5 == 0:
                torso = f"({p.torso_xy[0]:+.3f}, {p.torso_xy[1]:+.3f})"
                print(
                    f"{t:6.2f} {len(det.people):6d} {p.track_id:3d} {p.legs_seen:4d}  {torso:>22}  {truth_txt:>16}"
                    f"  {err * 100:.1f} cm"
                )
        else:
            print(f"{t:6.2f} {0:6d} {'-':>3} {'-':>4}  {'(not yet confirmed)':>22}  {truth_txt:>16}")
    errors = np.array(errors)
    print(
        f"\n{len(run)} scans: coworker found in {found} ({found / len(run):.0%}; a new person is confirmed on its"
        f" third scan), torso error RMS {np.sqrt(np.mean(errors**2)) * 100:.1f} cm,"
        f" max {errors.max() * 100:.1f} cm"
    )
    for learned in (True, False):  # the furniture alone, with and without the background model
        check = LaserPipeline(angles, LaserConfig(), scanner_in_base=pose)
        if learned:
            check.background = pipe.background
        n = sum(len(check.process(r, t).people) for t, r, _ in empty)
        print(
            f"empty cell {'with' if learned else 'without'} the background model:"
            f" {n} people reported in {len(empty)} scans"
        )


if __name__ == "__main__":
    main()
