"""Programming by demonstration on the twin, headless, through the API the web HMI's buttons call.

Teaches three points by pushing the virtual hand on the handle (the precision hand-guiding
controller moves the TCP along one axis at a time), closes the gripper, saves the program as JSON,
loads it back and plays it through the Robot protocol (the same player drives a real iiwa through
the KST client). Prints each taught pose and how closely the playback reached it.

    python examples/teach_program.py            # ~5 s
    safecobot view                              # the same, in the browser: http://127.0.0.1:8080
    safecobot view teach --kst 172.31.1.147     # on a real iiwa (KST server): push the handle, no jog (docs/hmi.md)
"""

import tempfile
import time
from pathlib import Path

import numpy as np

from safecobot.apps.viewer import load_program, save_program, twin_teach_session

wall = time.perf_counter()
session = twin_teach_session("iiwa14")  # twin + 1.2 kg tool + virtual hand, at HOME
start = session.tcp_pose()[:3, 3]
print(f"TCP at start: {np.round(1000 * start, 2)} mm (base frame)")
for axis in ("+x", "+y", "-z"):  # the page's "Jog +x" ... buttons
    session.jog(axis)  # 20 N on the handle for 0.6 s
    session.run_until_rest()  # hand-guiding until the robot has settled
    step = session.save_pose()  # "Save pose": the exact TCP pose and the joints
    print(f"taught {step.name} after jog {axis}: {np.round(1000 * np.array(step.position), 2)} mm")
session.gripper(False)  # "Gripper close": digital output 0 on

path = save_program(session.program, Path(tempfile.mkdtemp()) / "program.json")
program = load_program(path)
print(f"saved and reloaded {path} ({len(program.steps)} steps)")

session.jog("+z")  # move away, open the gripper, then play
session.run_until_rest()
session.robot.set_digital_output(0, False)
session.load(program)
player = session.play()
session.run_until_rest(30.0)
for step, T in zip(program.moves, player.reached):
    err = np.linalg.norm(T[:3, 3] - np.array(step.position))
    print(f"played {step.name}: TCP error {1e6 * err:.1f} um")
    assert err < 5e-5
assert session.robot.digital_outputs[0], "the program ends with the gripper closed"
print(
    f"gripper output 0 = {bool(session.robot.digital_outputs[0])} (closed); "
    f"{session.robot.time():.2f} s simulated in {time.perf_counter() - wall:.1f} s"
)
