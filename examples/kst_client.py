"""Drive a (simulated) KUKA iiwa over the KUKA Sunrise Toolbox protocol with ``KstClient``.

Starts a :class:`~safecobot.interfaces.kst.KstServer` on a free loopback port with the MuJoCo
twin behind it (what ``safecobot serve kst`` runs), then uses the client exactly as against a real
robot: reads the getters, runs a joint PTP and a straight line, streams about one second of joint
targets at 1 kHz through the ``Robot`` protocol (``command_joint_positions`` + ``step``, what every
safecobot controller calls), and disconnects. Units are SI everywhere (m, rad, s); the wire's mm
and A-B-C angles stay inside the codec.

Pass ``--host 172.31.1.147`` to skip the simulator and talk to a real robot running the KST
``MatlabToolboxServer`` app (port 30001). This moves the robot: keep the enabling switch in hand.
Nothing here is a safety function. Runs in about 10 s.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from safecobot import robots
from safecobot.interfaces.kst import KstClient, KstServer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", help="a real KST server (default: start the simulator on loopback)")
    ap.add_argument("--port", type=int, default=30001)
    args = ap.parse_args()

    server = None
    if args.host is None:
        from safecobot.sim import TwinRobot

        twin = TwinRobot(robots.iiwa14(), q0=robots.HOME)
        twin.command_joint_positions(robots.HOME)
        server = KstServer(twin, port=0).start()
        host, port = server.address
        print(f"simulated KST server on {host}:{port}")
    else:
        host, port = args.host, args.port
    try:
        with KstClient(host, port, model=robots.iiwa14(), timeout=3.0) as iiwa:
            q = iiwa.getJointsPos()
            T = iiwa.getEEFPos()
            print("joints [deg]:", np.round(np.degrees(q), 2))
            print("TCP position [m]:", np.round(T[:3, 3], 4), " round trip:", f"{iiwa.ping() * 1e3:.2f} ms")
            print("measured torques [N m]:", np.round(iiwa.getJointsMeasuredTorques(), 2))

            t0 = time.monotonic()
            target = robots.HOME + np.radians([15, -5, 0, 10, 0, -10, 20])
            iiwa.movePTPJointSpace(target, 0.5)  # blocks until the second "done"
            print(
                f"joint PTP done in {time.monotonic() - t0:.2f} s; error "
                f"{np.degrees(np.abs(iiwa.getJointsPos() - target).max()):.3f} deg"
            )

            T = iiwa.getEEFPos()
            T[2, 3] -= 0.05
            t0 = time.monotonic()
            iiwa.movePTPLineEEF(T, 0.1)  # 5 cm down at 0.1 m/s
            print(f"line done in {time.monotonic() - t0:.2f} s; TCP z = {iiwa.getEEFPos()[2, 3]:.4f} m")

            # 1 kHz soft real-time streaming through the Robot protocol (enters DirectServo itself)
            q0 = iiwa.joint_positions()
            t0 = time.perf_counter()
            n = 1000
            for k in range(n):
                q = q0.copy()
                q[6] += 0.1 * (1.0 - math.cos(2 * math.pi * k / n))
                iiwa.command_joint_positions(q)
                iiwa.step()  # sends the target, reads the joint feedback, waits for the next millisecond
            rate = n / (time.perf_counter() - t0)
            lag = q[6] - iiwa.latest_joint_positions()[6]
            iiwa.stop_servo()
            print(
                f"streamed {n} joint targets at {rate:.0f} Hz, joint 7 lag at the end {math.degrees(lag):.2f} deg, "
                f"{iiwa.timeouts} timeouts"
            )
            print("external torques [N m]:", np.round(iiwa.getJointsExternalTorques(), 3))
            print("TCP force [N]:", np.round(iiwa.getEEF_Force(), 3))
            iiwa.movePTPJointSpace(robots.HOME, 0.5)
        print("disconnected")
    finally:
        if server is not None:
            server.stop()


if __name__ == "__main__":
    main()
