"""The dynamics benchmark's own logic: symbolic generator, metrics, targets, reference robot, end-to-end run."""

import json
import math
from typing import Any

import numpy as np
import pytest
import sympy as sp

import safecobot as sc
from safecobot.apps.bench import dynamics as bench
from safecobot.apps.bench._metrics import christoffel_error, crossover, mass_matrix_error, rel_err
from safecobot.apps.bench._report import write_section
from safecobot.apps.bench._symbolic import _chain_rule, generate_christoffel, symbolic_mass_matrix
from safecobot.robots.inertia import principal_moments
from safecobot.robots.reference_robots import CHRISTOFFEL_5DOF_PUBLISHED_INERTIA


# ----------------------------------------------------------------------------- symbolic generator
def test_symbolic_mass_matrix_matches_gdahj():
    m = sc.robots.random_chain(3, seed=11)
    q, M = symbolic_mass_matrix(m)
    f = sp.lambdify([q], M.tolist(), modules="math")
    for qv in np.random.default_rng(0).uniform(-np.pi, np.pi, (3, 3)):
        assert rel_err(np.array(f(qv), dtype=float), sc.dynamics.mass_matrix(m, qv)) < 1e-12


def test_chain_rule_over_cse_equals_direct_differentiation():
    x, y = sp.symbols("q1 q2")
    exprs = [sp.sin(x) * sp.cos(y) ** 2 + x * y, sp.cos(x * y) * sp.sin(x) * sp.cos(y)]
    repl, red = sp.cse(exprs)
    assert repl, "the test needs shared subexpressions"
    defs, derivs = _chain_rule(repl, red, (x, y))
    subs: dict = {}
    for s, e in defs:  # back-substitute in evaluation order
        subs[s] = e.subs(subs)
    for k, v in enumerate((x, y)):
        for r, e in enumerate(exprs):
            assert sp.simplify(derivs[k][r].subs(subs) - sp.diff(e, v)) == 0


@pytest.mark.parametrize(
    "model", [sc.robots.random_chain(2, seed=5), sc.robots.random_chain(3, seed=6)], ids=["random2", "random3"]
)
def test_symbolic_christoffel_reproduces_recursive(model):
    sym = generate_christoffel(model)
    n = model.n
    assert sym.generation_s > 0 and "def " in sym.source
    assert len(sym.function(np.zeros(n))) == n * n * (n + 1) // 2  # unique k, i <= j entries only
    for q in np.random.default_rng(1).uniform(-np.pi, np.pi, (4, n)):
        G_sym, G = sym(q), sc.dynamics.christoffel(model, q)
        assert rel_err(G_sym, G) < 1e-10
        assert christoffel_error(G, G_sym) < 1e-10
        np.testing.assert_array_equal(G_sym, G_sym.transpose(0, 2, 1))


# ----------------------------------------------------------------------------- metrics
def test_crossover_needs_the_candidate_to_stay_ahead():
    sizes = [2, 4, 6, 8, 10]
    base = [1.0] * 5
    assert crossover(sizes, [2, 0.5, 2, 0.9, 0.8], base) == 8  # the lone win at 4 does not count
    assert crossover(sizes, [0.1] * 5, base) == 2
    assert crossover(sizes, [0.5, 0.5, 0.5, 0.5, 1.5], base) is None


def test_error_metrics():
    A = np.arange(9.0).reshape(3, 3)
    assert mass_matrix_error(A, A + 0.09) == pytest.approx(0.09)
    G = np.full((2, 2, 2), 1.0)
    assert christoffel_error(G, G) == 0.0
    # one entry of 8 off by (1 - 3)/(1 + 3): e = 2/8 * 0.5
    G_hat = G.copy()
    G_hat[0, 0, 0] = 3.0
    assert christoffel_error(G, G_hat) == pytest.approx(0.125)
    # entries below the threshold are skipped, as in the reference script
    G[1, 1, 1], G_hat[1, 1, 1] = 1e-16, 5.0
    assert christoffel_error(G, G_hat) == pytest.approx(0.125)


def _fake_results(iiwa_ratio=1.2, ratio30=0.5, speedup7=12.0, speedup7_out=14.0, cross=12, err=1e-15, plain_ratio=1.3):
    rows = [
        {
            "n": n,
            "gdahj_kernel_s": 1.0,
            "crba_kernel_s": 0.9 + 0.01 * n,
            "gdahj_thesis_s": 1.0,
            "crba_thesis_s": 0.9 + 0.01 * n,
            "rel_err_gdahj_vs_pin": err,
            "rel_err_crba_vs_pin": 1e-16,
        }
        for n in range(2, 21)
    ]
    api = [
        {"robot": "iiwa14", "n": 7, "function": "mass_matrix", "time_ratio": iiwa_ratio, "rel_err_vs_pin": 1e-16},
        {"robot": "random30-seed0", "n": 30, "function": "mass_matrix", "time_ratio": ratio30, "rel_err_vs_pin": 1e-16},
    ]
    return {
        "mass_sweep": {"rows": rows, "crossover_kernel": cross, "crossover_thesis": cross},
        "christoffel": [{"n": 7, "speedup": speedup7, "speedup_out": speedup7_out, "rel_err_vs_pin": 1e-16}],
        "api": api,
        "plain_vs_out": [
            {"robot": "iiwa14", "function": "dynamics.christoffel", "plain_over_out": plain_ratio},
            {"robot": "iiwa14", "function": "dynamics.mass_matrix", "plain_over_out": 1.1},
            {"robot": "iiwa14", "function": "kinematics.pinv", "plain_over_out": None},
        ],
    }


def test_targets_pass_and_fail_as_measured():
    assert all(t["pass"] for t in bench.evaluate_targets(_fake_results()))
    misses: list[dict[str, Any]] = [
        dict(iiwa_ratio=1.51),
        dict(ratio30=1.01),
        dict(speedup7=11.9),
        dict(speedup7=13.0, speedup7_out=12.5),  # out= must be faster than the plain call
        dict(cross=14),
        dict(cross=None),
        dict(err=2e-10),
        dict(plain_ratio=2.01),
    ]
    for kw in misses:
        passed = [t["pass"] for t in bench.evaluate_targets(_fake_results(**kw))]
        assert passed.count(False) == 1, kw
    crossing = bench.evaluate_targets(_fake_results(cross=12))[3]
    assert crossing["measured"] == "n = 12 (CRBA/GDAHJ time 1.020 there)"
    worst = bench.evaluate_targets(_fake_results(err=3e-9))[-1]
    assert "3.0e-09" in worst["measured"] and "GDAHJ" in worst["measured"]
    plain = bench.evaluate_targets(_fake_results(plain_ratio=2.5))[-2]
    assert plain["measured"] == "worst 2.50x (dynamics.christoffel)" and not plain["pass"]


# ----------------------------------------------------------------------------- reference robot
def test_christoffel_5dof_holds_the_published_table():
    m = sc.robots.christoffel_5dof()
    assert m.n == 5
    np.testing.assert_array_equal(
        m.alpha, [0.8147236863931789, 0.9057919370756192, 0.1269868162935061, 0.9133758561390194, 0.6323592462254095]
    )
    np.testing.assert_array_equal(
        m.a, [0.0975404049994095, 0.2784982188670484, 0.5468815192049838, 0.9575068354342976, 0.9648885351992765]
    )
    np.testing.assert_array_equal(
        m.d, [0.1576130816775483, 0.9705927817606157, 0.9571669482429456, 0.4853756487228412, 0.8002804688888001]
    )
    np.testing.assert_array_equal(
        m.mass, [0.7060460880196088, 0.0318328463774207, 0.27692298496089, 0.0461713906311539, 0.0971317812358475]
    )
    np.testing.assert_array_equal(m.com[3], [0.6787351548577735, 0.7577401305783334, 0.7431324681249162])
    # table columns xx yy zz xy xz yz, link 4
    I4 = CHRISTOFFEL_5DOF_PUBLISHED_INERTIA[3]
    assert (I4[0, 0], I4[1, 1], I4[2, 2]) == (0.8116616325462668, 0.4895182623451257, 0.5842175412705992)
    assert (I4[0, 1], I4[0, 2], I4[1, 2]) == (-0.2576107247940059, 0.058005506394575, 0.0126595836381075)
    np.testing.assert_array_equal(I4, I4.T)


def test_christoffel_5dof_repairs_only_the_infeasible_links():
    m = sc.robots.christoffel_5dof()
    for i, published in enumerate(CHRISTOFFEL_5DOF_PUBLISHED_INERTIA):
        lam = principal_moments(published)
        feasible = lam[0] + lam[1] >= lam[2]
        assert feasible == (i not in (0, 3))  # links 1 and 4 violate the triangle inequality
        if feasible:
            np.testing.assert_array_equal(m.inertia[i], published)
        else:
            assert np.trace(m.inertia[i]) == pytest.approx(np.trace(published), rel=1e-12)
            fixed = principal_moments(m.inertia[i])
            assert 0.0 < (fixed[0] + fixed[1] - fixed[2]) / fixed[2] < 2e-6  # just inside the boundary


# ----------------------------------------------------------------------------- end to end
@pytest.mark.slow
def test_quick_suite_runs_end_to_end(tmp_path):
    md, out = tmp_path / "docs" / "benchmarks.md", tmp_path / "out"
    write_section(md, "capsules", "## Capsules\n\nother suite")
    res = bench.run(quick=True, markdown=md, out=out)
    json.dumps(res)  # the CLI stores it as JSON

    text = md.read_text()
    assert "other suite" in text  # the other suite's section survives
    for heading in (
        "## Dynamics",
        "### Targets",
        "| target | required | measured | result |",
        "| DoF | GDAHJ (thesis set-up) | CRBA (thesis set-up) | CRBA/GDAHJ | GDAHJ kernel | CRBA kernel |",
        "Pinocchio route call",
        "symbolic Lagrangian",
        "| robot | function | safecobot | Pinocchio |",
        "### Plain calls vs preallocated (out=) calls",
        "| robot | function | plain call | out= call | plain / out= |",
        "christoffel(out=) call",
        "`safecobot bench dynamics --quick`",
    ):
        assert heading in text, heading
    for name in res["figures"]:
        assert (out / name).stat().st_size > 0 and (md.parent / "img" / name).stat().st_size > 0
        assert f"(img/{name})" in text

    times = [v for r in res["mass_sweep"]["rows"] for k, v in r.items() if k.endswith("_s")]
    times += [v for r in res["christoffel"] for k, v in r.items() if k.endswith("_s")]
    times += [r["ours_s"] for r in res["api"]] + [r["pin_s"] for r in res["api"]]
    times += [r["plain_s"] for r in res["plain_vs_out"]] + [r["out_s"] for r in res["plain_vs_out"] if r["out_s"]]
    functions = {r["function"] for r in res["plain_vs_out"]}
    for module in (sc.kinematics, sc.dynamics):  # every public function of both packages is timed
        for name in module.__all__:
            if callable(getattr(module, name)) and not isinstance(getattr(module, name), type):
                assert any(f.split(" ")[0] == f"{module.__name__.split('.')[-1]}.{name}" for f in functions), name
    times += [res["symbolic"]["generation_s"], res["symbolic"]["symbolic_call_s"], res["symbolic"]["ours_call_s"]]
    assert times and all(math.isfinite(t) and t > 0 for t in times)
    assert res["symbolic"]["n"] == 3 and res["symbolic"]["error_eq549"] < 1e-10
    assert len(res["targets"]) == 6
    assert "### Targets (issue" not in text
    assert sum(t["pass"] for t in res["targets"]) == text.split("### Targets")[1].split("###")[0].count("| PASS |")
