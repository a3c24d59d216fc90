"""ISO/TS 15066 protective separation distance (5.5.4) and the time below it."""

import numpy as np
import pytest

from safecobot.cell.ssm import SsmParameters, protective_distance, violation_time


def test_protective_distance_matches_the_formula_by_hand():
    p = SsmParameters(reaction_time_s=0.1, stop_deceleration_mps2=2.0, intrusion_m=0.2, human_uncertainty_m=0.05)
    v_h, v_r = 1.6, 0.5
    t_s = v_r / 2.0
    expected = v_h * (0.1 + t_s) + v_r * 0.1 + v_r**2 / 4.0 + 0.2 + 0.05 + p.robot_uncertainty_m
    assert protective_distance(np.array([v_h]), np.array([v_r]), p)[0] == pytest.approx(expected, rel=1e-15)


def test_moving_apart_counts_as_standing_and_the_constant_part_remains():
    p = SsmParameters()
    s = protective_distance(np.array([-1.0, 0.0]), np.array([-0.3, 0.0]), p)
    assert s[0] == s[1] == pytest.approx(p.intrusion_m + p.human_uncertainty_m + p.robot_uncertainty_m)


def test_violation_time_adds_the_samples_below():
    t = np.arange(0.0, 1.0, 0.01)
    d = np.where((t >= 0.3) & (t < 0.5), 0.1, 1.0)
    assert violation_time(t, d, np.full_like(t, 0.2)) == pytest.approx(0.2, abs=1e-12)
    assert violation_time(t[:1], d[:1], np.zeros(1)) == 0.0
