"""Capsule distances: one pair, and the iiwa14 against a five-capsule coworker (thesis sec. 3.1-3.2).

Run: python examples/capsule_distance.py   (no network, a few seconds including compilation)
"""

import numpy as np

import safecobot as sc

# one pair: a 1 m horizontal bar of radius 5 cm and a vertical post of radius 10 cm
r = sc.geometry.capsule_distance([0, 0, 0], [1, 0, 0], 0.05, [0.5, 0.4, -0.5], [0.5, 0.4, 0.5], 0.10)
print(f"bar vs post: {r.distance:.3f} m, closest axis points {r.point_1} and {r.point_2}, normal {r.normal}")

# the robot at a bent configuration, capsules from its model, in the base frame
model = sc.robots.iiwa14()
q = np.radians([0, 40, 0, -70, 0, 60, 0])
PA, UA, RA = sc.kinematics.capsule_endpoints(model, q)

# a coworker 1.2 m in front of the robot: torso, two upper arms, two forearms (thesis Fig. 3.8)
PB = np.array([[1.2, 0.0, 0.0], [1.2, 0.2, 0.45], [1.05, 0.25, 0.2], [1.2, -0.2, 0.45], [1.1, -0.25, 0.2]])
UB = np.array([[1.2, 0.0, 0.5], [1.05, 0.25, 0.2], [0.85, 0.2, 0.25], [1.1, -0.25, 0.2], [1.15, -0.2, -0.1]])
RB = np.array([0.17, 0.05, 0.045, 0.05, 0.045])

result = sc.geometry.PairwiseResult(len(RA), len(RB))
sc.geometry.pairwise(PA, UA, RA, PB, UB, RB, out=result)
i, j = result.index
print(f"robot capsule {model.capsules[i].name or i} vs human capsule {j}: {result.distance:.3f} m")
print(f"  on the robot axis {result.point_a.round(3)}, on the human axis {result.point_b.round(3)}")
print(f"  normal robot -> human {result.normal.round(3)}")
print("distance matrix [m] (rows: robot capsules, columns: human capsules):")
print(np.array2string(result.distances, precision=3, suppress_small=True))

# the human steps closer: the same result object is refilled in place
sc.geometry.pairwise(PA, UA, RA, PB - [0.5, 0, 0], UB - [0.5, 0, 0], RB, out=result)
print(f"after a 0.5 m step towards the robot: {result.distance:.3f} m" + (" (overlap)" if result.distance < 0 else ""))
