"""The twin's five coworker IMUs streamed over UDP to a receiver on 127.0.0.1, in real time.

The cell runs 2 s (robot holding its pose, coworker walking around the table); its IMU readings
(100 Hz, quaternions (w, x, y, z) in each sensor's reference frame) go out one datagram per
sensor through a link that drops 3 %, repeats 2 % and holds back 3 % of them (seeded). The
receiver, draining its socket in a background thread, reports per sensor what arrived, what it
detected as lost, reordered and repeated, and the latest orientation with its age.
"""

import math

from safecobot.interfaces.imu import ImuReceiver, ImuSender
from safecobot.sim.imu_feed import LinkFaults, stream_cell

NAMES = ("chest", "upper_arm_left", "forearm_left", "upper_arm_right", "forearm_right")


def main(duration: float = 2.0) -> None:
    faults = LinkFaults(drop=0.03, duplicate=0.02, reorder=0.03, reorder_by=2, seed=7)
    with ImuReceiver("127.0.0.1", 0, expected=NAMES) as rx, ImuSender("127.0.0.1", rx.port) as tx:
        rx.start()  # background thread: poll() just hands over
        print(f"receiver on udp://127.0.0.1:{rx.port}; streaming {duration:g} s of the twin cell ...")
        run = stream_cell(tx, duration, seed=1, faults=faults)
        samples = rx.wait(0.5)
        while more := rx.wait(0.1):
            samples += more
        stats = rx.all_stats()
        stale = rx.stale(0.05)  # nothing newer than 50 ms: the stream has ended
    log = run.log
    print(
        f"sent {len(run.readings)} readings x {len(NAMES)} IMUs in {run.wall_time:.2f} s "
        f"({run.pacing.missed_deadlines} missed deadlines); link dropped {len(log.dropped)}, repeated "
        f"{len(log.duplicated)}, reordered {len(log.reordered)} samples"
    )
    print(f"receiver: {rx.datagrams} datagrams, {rx.malformed} malformed, {len(samples)} new samples")
    print(
        f"{'IMU':16s} {'id':>2s} {'recv':>5s} {'lost':>4s} {'reord':>5s} {'dup':>3s}  latest (w, x, y, z)"
        "                      seq   latency"
    )
    for name in NAMES:
        s = stats[name]
        q = ", ".join(f"{v:+.4f}" for v in s.latest.quat_wxyz)
        print(
            f"{name:16s} {s.sensor_id:2d} {s.received:5d} {s.lost:4d} {s.reordered:5d} {s.duplicates:3d}  "
            f"({q})  {s.latest.sequence:4d} {s.latency * 1e3:6.2f} ms"
        )
    chest = [r.sample.quat_wxyz for r in samples if r.sample.name == "chest"]
    turn = max(2 * math.degrees(math.acos(min(1.0, abs(float(chest[0] @ q))))) for q in chest)
    print(f"the chest IMU turned up to {turn:.0f} deg from its first orientation as the coworker walked")
    print(f"stale after the run (nothing for > 50 ms): {list(stale)}")


if __name__ == "__main__":
    main()
