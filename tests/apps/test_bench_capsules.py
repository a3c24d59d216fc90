"""The capsules benchmark's building blocks on small sizes (the full run is `safecobot bench capsules`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rich.console import Console

from safecobot.apps.bench import capsules as B


def test_eq310_stats_against_numpy():
    rng = np.random.default_rng(61)
    A = np.triu(rng.uniform(0, 4, (20, 20)), 1)
    Bm = A * (1 + rng.normal(0, 1e-9, A.shape))
    Bm[0, 1:5] = A[0, 1:5]  # some identical pairs
    emax, emin, emean, same = B.eq310_stats(A, np.triu(Bm, 1))
    iu = np.triu_indices(20, 1)
    a, b = np.sqrt(A[iu]), np.sqrt(np.triu(Bm, 1)[iu])
    e = 2 * np.abs(a - b) / (a + b)
    assert emax == np.max(e) and emin == np.min(e[e > 0]) and np.isclose(emean, e.mean())
    assert same == np.mean(a == b)


@pytest.mark.slow
def test_sweep_report_and_targets(tmp_path: Path):
    with (tmp_path / "log.txt").open("w") as log:
        sweep = B.all_pairs_sweep((10, 40), quick=True, console=Console(file=log))
    res: dict[str, Any] = {
        "quick": True,
        "machine": "test",
        "wall_s": 1.0,
        "where_k": 80,
        "sweep": sweep,
        "where": B.where_frequencies(80),
    }
    for r in res["sweep"]:
        assert set(r["time_s"]) == set(B.METHODS) and r["error"]["max"] < 1e-5
    assert abs(sum(res["where"].values()) - 1.0) < 1e-12
    res["pairwise"] = B.pairwise_comparison(rounds=1)
    assert res["pairwise"]["max_abs_diff_vs_coal"] < 1e-7
    assert abs(res["pairwise"]["pin_min"] - res["pairwise"]["min_distance"]) < 1e-7
    res["targets"] = B.evaluate_targets(res)
    by_name = {t["target"]: t for t in res["targets"]}
    assert by_name["QR < 15 ns per pair at k = 2000"]["met"] is None  # not in this sweep
    for target, limit in (
        ("7x10 pairwise (plain, allocating) <= 3 µs", 3.0),
        ("7x10 pairwise(out=) <= 1.5 µs", 1.5),
        ("7x10 pairwise_packed (plain, allocating) <= 3 µs", 3.0),
        ("7x10 pairwise_packed(out=) <= 1.5 µs", 1.5),
        ("7x10 PairwiseQuery.run() <= 1.5 µs", 1.5),
    ):
        us = float(by_name[target]["measured"].split(" ")[0])
        assert by_name[target]["met"] == (us <= limit), target
    assert by_name["7x10 pairwise: plain call <= 2x its out= form"]["met"] in (True, False)
    assert by_name["7x10 pairwise_packed: plain call <= 2x its out= form"]["met"] in (True, False)
    body = B.markdown_body(res, B.save_figures(res["sweep"], [tmp_path]))
    assert "safecobot bench capsules --quick" in body and "### Targets\n" in body and "(issue" not in body
    for form in (B.PLAIN, B.OUT, B.PACKED_PLAIN, B.PACKED_OUT, B.QUERY):
        assert f"| {form} |" in body
    assert all((tmp_path / f).exists() for f in ("bench-capsules-time.png", "bench-capsules-error.png"))


def test_robot_human_sets_are_separated_capsule_chains():
    PA, UA, RA, PB, UB, RB = B.robot_human_sets()
    assert PA.shape == UA.shape == (7, 3) and PB.shape == UB.shape == (10, 3)
    np.testing.assert_array_equal(UA[:-1], PA[1:])  # a chain
    assert (RA > 0).all() and (RB > 0).all()
