"""``safecobot bench capsules``: QR method vs Ericson for capsule distances (thesis Figs. 3.5-3.7).

Measures, side by side in one process:

- all-pairs squared distances of k random segments in [-100, 100]^3, k = 10..5000, by the QR
  method and the three Ericson variants (time per call, ratios as in Fig. 3.6, ns per pair);
- the relative error of eq. 3.10 between QR and the published Ericson method (Fig. 3.7; max,
  min over the pairs that differ at all, mean, share of pairs that agree to the last bit);
- where the closest point of the QR parallelogram lies (the branch frequencies of the reference);
- the per-call cost of the 7 x 10 robot-human query in each of its forms (plain
  :func:`safecobot.geometry.pairwise`, with ``out=``, :func:`~safecobot.geometry.pairwise_packed`,
  :class:`~safecobot.geometry.PairwiseQuery`) next to coal's capsule distance and Pinocchio's
  ``computeDistances`` (both imported here only).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from numba import njit
from rich.console import Console
from rich.table import Table

from ... import geometry
from ...geometry import _qr_kernels as Q
from ._report import machine_description, markdown_table, write_section
from ._timing import compare, fmt_time

COMMAND = "safecobot bench capsules"
SEED = 2019
SIZES = (10, 20, 50, 100, 200, 500, 1000, 2000, 5000)
QUICK_SIZES = (10, 100, 500, 1000)
METHODS = ("qr", "ericson", "ericson-modified", "ericson-branchless")
#: Targets: QR vs Ericson for k >= 500, ns per pair at k = 2000, and the 7 x 10 query's per-call costs
#: (the plain call, the preallocated forms, and the plain call at most twice its preallocated form).
TARGET_SPEEDUP, TARGET_SPEEDUP_FROM_K, TARGET_NS_PAIR, TARGET_NS_AT_K = 1.15, 500, 15.0, 2000
TARGET_PLAIN_US, TARGET_PREALLOCATED_US, TARGET_PLAIN_OVER_OUT = 3.0, 1.5, 2.0
ROBOT_K, HUMAN_K = 7, 10


def random_set(k: int, seed: int = SEED) -> tuple[np.ndarray, np.ndarray]:
    """k segments with both end points uniform in [-100, 100]^3 (the thesis' set-up)."""
    rng = np.random.default_rng(seed + k)
    return rng.uniform(-100.0, 100.0, (k, 3)), rng.uniform(-100.0, 100.0, (k, 3))


@njit(cache=True)
def eq310_stats(D2a, D2b):
    """Eq. 3.10 over the strict upper triangles of two squared-distance matrices.

    Returns (max, min over pairs that differ, mean, share of identical pairs); a pair of zeros
    counts as identical (relative error 0).
    """
    k = D2a.shape[0]
    emax, emin, esum = 0.0, np.inf, 0.0
    same = 0
    n = 0
    for i in range(k):
        for j in range(i + 1, k):
            a = np.sqrt(D2a[i, j])
            b = np.sqrt(D2b[i, j])
            n += 1
            if a == b:
                same += 1
                continue
            e = 2.0 * abs(a - b) / (a + b)
            esum += e
            emax = max(emax, e)
            emin = min(emin, e)
    return emax, (emin if emin < np.inf else 0.0), esum / max(n, 1), same / max(n, 1)


def all_pairs_sweep(sizes, quick: bool, console: Console) -> list[dict]:
    """Time per call of every method at every k, interleaved rounds, plus the eq. 3.10 error."""
    rows = []
    for k in sizes:
        P, U = random_set(k)
        outs = {m: np.empty((k, k)) for m in METHODS}
        calls: dict[str, Callable[[], object]] = {
            m: partial(geometry.all_pairs_squared, P, U, m, out=outs[m]) for m in METHODS
        }
        for f in calls.values():  # compile / warm caches before timing
            f()
        rounds = 3 if quick else (25 if k <= 200 else 11 if k <= 1000 else 5)
        t = compare(calls, rounds=rounds, target_s=5e-3 if quick else 2e-2, warmup=1 if k >= 2000 else 3)
        pairs = k * (k - 1) // 2
        emax, emin, emean, same = eq310_stats(outs["qr"], outs["ericson"])
        row = {
            "k": k,
            "pairs": pairs,
            "time_s": t,
            "ns_per_pair": {m: t[m] / pairs * 1e9 for m in METHODS},
            "ericson_over_qr": t["ericson"] / t["qr"],
            "modified_over_qr": t["ericson-modified"] / t["qr"],
            "ericson_over_modified": t["ericson"] / t["ericson-modified"],
            "branchless_over_qr": t["ericson-branchless"] / t["qr"],
            "error": {"max": emax, "min_nonzero": emin, "mean": emean, "identical_share": same},
        }
        rows.append(row)
        console.print(
            f"k = {k:5d}: qr {fmt_time(t['qr'])} ({row['ns_per_pair']['qr']:.1f} ns/pair), ericson/qr"
            f" {row['ericson_over_qr']:.2f}, branch-free ericson/qr {row['branchless_over_qr']:.2f}"
        )
    return rows


def where_frequencies(k: int = 2000) -> dict:
    """Share of random pairs whose closest parallelogram point lies in each region (WHERE_* codes)."""
    P, U = random_set(k)
    counts = np.zeros(len(Q.WHERE_NAMES), np.int64)
    Q.qr_where_histogram(P, U, counts)
    return {name: float(c / counts.sum()) for name, c in zip(Q.WHERE_NAMES, counts)}


# --------------------------------------------------------------------------- 7 x 10 robot vs human
def robot_human_sets(seed: int = SEED):
    """A 7-capsule arm-like chain and a 10-capsule human (torso, head, arms, legs) 0.3-1 m away."""
    rng = np.random.default_rng(seed)
    joints = np.cumsum(np.vstack([[0.0, 0.0, 0.0], rng.normal(0.0, 0.15, (ROBOT_K, 3)) + [0.05, 0.0, 0.12]]), axis=0)
    PA, UA, RA = joints[:-1], joints[1:], np.linspace(0.09, 0.05, ROBOT_K)
    c = np.array([0.9, 0.1, 0.0])
    bones = [
        ((0, 0, 0.9), (0, 0, 1.4), 0.16),
        ((0, 0, 1.5), (0, 0, 1.65), 0.1),
        ((0, 0.2, 1.35), (0.1, 0.25, 1.1), 0.05),
        ((0.1, 0.25, 1.1), (-0.1, 0.2, 0.9), 0.045),
        ((0, -0.2, 1.35), (-0.1, -0.25, 1.1), 0.05),
        ((-0.1, -0.25, 1.1), (-0.3, -0.2, 1.15), 0.045),
        ((0, 0.1, 0.9), (0, 0.12, 0.5), 0.08),
        ((0, 0.12, 0.5), (0, 0.12, 0.05), 0.06),
        ((0, -0.1, 0.9), (0, -0.12, 0.5), 0.08),
        ((0, -0.12, 0.5), (0.05, -0.12, 0.05), 0.06),
    ]
    PB = np.array([b[0] for b in bones]) + c
    UB = np.array([b[1] for b in bones]) + c
    RB = np.array([b[2] for b in bones])
    return PA, UA, RA, PB, UB, RB


def _coal_objects(P, U, R):
    import coal

    objs, tfs = [], []
    for p, u, r in zip(P, U, R):
        objs.append(coal.Capsule(float(r), float(np.linalg.norm(u - p))))
        tfs.append(coal.Transform3s())
    return objs, tfs


def _rotation_z_to(d):
    """Rotation whose z column is the unit vector along d (coal capsules lie along local z)."""
    z = d / np.linalg.norm(d)
    x = np.cross([1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


PLAIN = "safecobot pairwise (plain, allocating)"
OUT = "safecobot pairwise(out=)"
PACKED_PLAIN = "safecobot pairwise_packed (plain, allocating)"
PACKED_OUT = "safecobot pairwise_packed(out=)"
QUERY = "safecobot PairwiseQuery.run()"


def pairwise_comparison(rounds: int) -> dict:
    """Per-call cost of the 7 x 10 query: ours vs coal (Python loop) vs Pinocchio computeDistances."""
    import coal
    import pinocchio as pin

    PA, UA, RA, PB, UB, RB = robot_human_sets()
    res = geometry.PairwiseResult(ROBOT_K, HUMAN_K)
    geometry.pairwise(PA, UA, RA, PB, UB, RB, out=res)
    A, B = geometry.pack_capsules(PA, UA, RA), geometry.pack_capsules(PB, UB, RB)
    res_packed = geometry.PairwiseResult(ROBOT_K, HUMAN_K)
    query = geometry.PairwiseQuery(ROBOT_K, HUMAN_K)
    query.a[:], query.b[:] = A, B
    assert np.array_equal(query.run().distances, res.distances)
    objs_a, tfs_a = _coal_objects(PA, UA, RA)
    objs_b, tfs_b = _coal_objects(PB, UB, RB)
    req, cres = coal.DistanceRequest(), coal.DistanceResult()

    def place(P, U, tfs):  # end points -> capsule poses (coal and Pinocchio need poses; not timed)
        for p, u, tf in zip(P, U, tfs):
            tf.setRotation(_rotation_z_to(u - p))
            tf.setTranslation(0.5 * (p + u))

    def coal_all():
        best = np.inf
        for oa, ta in zip(objs_a, tfs_a):
            for ob, tb in zip(objs_b, tfs_b):
                cres.clear()
                best = min(best, coal.distance(oa, ta, ob, tb, req, cres))
        return best

    place(PA, UA, tfs_a)
    place(PB, UB, tfs_b)
    coal_matrix = np.array(
        [
            [coal.distance(oa, ta, ob, tb, req, coal.DistanceResult()) for ob, tb in zip(objs_b, tfs_b)]
            for oa, ta in zip(objs_a, tfs_a)
        ]
    )

    gmodel = pin.GeometryModel()
    for n, (o, t) in enumerate(zip(objs_a + objs_b, tfs_a + tfs_b)):
        gmodel.addGeometryObject(pin.GeometryObject(f"c{n}", 0, pin.SE3(t.getRotation(), t.getTranslation()), o))
    for i in range(ROBOT_K):
        for j in range(HUMAN_K):
            gmodel.addCollisionPair(pin.CollisionPair(i, ROBOT_K + j))
    gdata = pin.GeometryData(gmodel)
    for n, t in enumerate(tfs_a + tfs_b):
        gdata.oMg[n] = pin.SE3(t.getRotation(), t.getTranslation())

    def pin_distances():
        pin.computeDistances(gmodel, gdata)
        return min(r.min_distance for r in gdata.distanceResults)

    candidates = {
        PLAIN: lambda: geometry.pairwise(PA, UA, RA, PB, UB, RB),
        OUT: lambda: geometry.pairwise(PA, UA, RA, PB, UB, RB, out=res),
        PACKED_PLAIN: lambda: geometry.pairwise_packed(A, B),
        PACKED_OUT: lambda: geometry.pairwise_packed(A, B, out=res_packed),
        QUERY: query.run,
        "coal: 70 distance calls": coal_all,
        "pinocchio computeDistances": pin_distances,
    }
    t = compare(candidates, rounds=rounds)
    pin_min = pin_distances()
    return {
        "times_s": t,
        "ours_us": t[OUT] * 1e6,
        "us": {name: t[name] * 1e6 for name in (PLAIN, OUT, PACKED_PLAIN, PACKED_OUT, QUERY)},
        "fastest_us": min(t[k] for k in t if k.startswith("safecobot")) * 1e6,
        "fastest_form": min((k for k in t if k.startswith("safecobot")), key=lambda k: t[k]),
        "max_abs_diff_vs_coal": float(np.abs(res.distances - coal_matrix).max()),
        "min_distance": res.distance,
        "closest_pair": list(res.index),
        "coal_min": float(coal_matrix.min()),
        "pin_min": float(pin_min),
        "dispatch_note": "the six input arrays cost the call ~0.6 µs (type test and unboxing) before the kernel runs",
    }


# --------------------------------------------------------------------------- targets, report
def evaluate_targets(res: dict) -> list[dict]:
    """Each target with the measured figure and met / MISSED (context rows: None)."""
    sweep = [r for r in res["sweep"] if r["k"] >= TARGET_SPEEDUP_FROM_K]
    out = []
    if sweep:
        worst = min(sweep, key=lambda r: r["ericson_over_qr"])
        out.append(
            {
                "target": f"QR >= 15% faster than Ericson (book) for all k >= {TARGET_SPEEDUP_FROM_K}",
                "measured": f"worst ericson/qr = {worst['ericson_over_qr']:.2f} (k = {worst['k']})",
                "met": worst["ericson_over_qr"] >= TARGET_SPEEDUP,
            }
        )
        wb = min(sweep, key=lambda r: r["branchless_over_qr"])
        out.append(
            {
                "target": "(context, no target) QR vs our branch-free Ericson, k >= 500",
                "measured": f"worst branch-free-ericson/qr = {wb['branchless_over_qr']:.2f} (k = {wb['k']})",
                "met": None,
            }
        )
    at = [r for r in res["sweep"] if r["k"] == TARGET_NS_AT_K]
    if at:
        ns = at[0]["ns_per_pair"]["qr"]
        out.append(
            {
                "target": f"QR < {TARGET_NS_PAIR:g} ns per pair at k = {TARGET_NS_AT_K}",
                "measured": f"{ns:.1f} ns",
                "met": ns < TARGET_NS_PAIR,
            }
        )
    else:
        out.append(
            {
                "target": f"QR < {TARGET_NS_PAIR:g} ns per pair at k = {TARGET_NS_AT_K}",
                "measured": "not measured (quick run)",
                "met": None,
            }
        )
    us = res["pairwise"]["us"]
    for form, limit in (
        (PLAIN, TARGET_PLAIN_US),
        (OUT, TARGET_PREALLOCATED_US),
        (PACKED_PLAIN, TARGET_PLAIN_US),
        (PACKED_OUT, TARGET_PREALLOCATED_US),
        (QUERY, TARGET_PREALLOCATED_US),
    ):
        out.append(
            {
                "target": f"7x10 {form.replace('safecobot ', '')} <= {limit:g} µs",
                "measured": f"{us[form]:.2f} µs",
                "met": us[form] <= limit,
            }
        )
    for plain, pre in ((PLAIN, OUT), (PACKED_PLAIN, PACKED_OUT)):
        ratio = us[plain] / us[pre]
        out.append(
            {
                "target": f"7x10 {plain.replace('safecobot ', '').split(' ')[0]}: plain call <= "
                f"{TARGET_PLAIN_OVER_OUT:g}x its out= form",
                "measured": f"{ratio:.2f}x",
                "met": ratio <= TARGET_PLAIN_OVER_OUT,
            }
        )
    return out


def _verdict(met) -> str:
    return "-" if met is None else ("met" if met else "**MISSED**")


def tables(res: dict) -> dict:
    """(header, rows) of every table of the report."""
    sw = res["sweep"]
    time_rows = [
        [
            str(r["k"]),
            *[fmt_time(r["time_s"][m]) for m in METHODS],
            *[f"{r['ns_per_pair'][m]:.1f}" for m in ("qr", "ericson", "ericson-branchless")],
        ]
        for r in sw
    ]
    ratio_rows = [
        [
            str(r["k"]),
            f"{r['ericson_over_qr']:.2f}",
            f"{r['modified_over_qr']:.2f}",
            f"{r['ericson_over_modified']:.2f}",
            f"{r['branchless_over_qr']:.2f}",
        ]
        for r in sw
    ]
    err_rows = [
        [
            str(r["k"]),
            f"{r['error']['max']:.2e}",
            f"{r['error']['min_nonzero']:.2e}",
            f"{r['error']['mean']:.2e}",
            f"{100 * r['error']['identical_share']:.1f} %",
        ]
        for r in sw
    ]
    pw = res["pairwise"]
    pw_rows = [
        [name, fmt_time(t), f"{t / pw['times_s'][OUT]:.1f}x"]
        for name, t in sorted(pw["times_s"].items(), key=lambda kv: kv[1])
    ]
    where = res["where"]
    where_rows = [
        [name, f"{100 * where[name]:.1f} %", ref]
        for name, ref in (
            ("C", "41.9 %"),
            ("A", "12.0 %"),
            ("B", "11.9 %"),
            ("D3", "12.1 %"),
            ("E3", "12.0 %"),
            ("vertex", "~10 % (4 x 2.5 %)"),
            ("parallel", "-"),
            ("point", "-"),
        )
    ]
    return {
        "time": (
            ["k", *[f"{m} time" for m in METHODS], "qr ns/pair", "ericson ns/pair", "branch-free ns/pair"],
            time_rows,
        ),
        "ratio": (["k", "ericson / qr", "modified / qr", "ericson / modified", "branch-free ericson / qr"], ratio_rows),
        "error": (["k", "max e (3.10)", "min e > 0", "mean e", "pairs identical"], err_rows),
        "pairwise": (["7 x 10 capsules, per call", "time", "vs pairwise(out=)"], pw_rows),
        "where": (["closest point", f"share (k = {res['where_k']})", "reference (200k pairs)"], where_rows),
        "targets": (
            ["target", "measured", "verdict"],
            [[t["target"], t["measured"], _verdict(t["met"])] for t in res["targets"]],
        ),
    }


def markdown_body(res: dict, figures: list[str]) -> str:
    t = tables(res)
    pw = res["pairwise"]
    quick = " --quick" if res["quick"] else ""
    big = max(res["sweep"], key=lambda r: r["k"])
    lines = [
        "## Capsules",
        "",
        f"Command: `{COMMAND}{quick}`"
        + (" (quick smoke run: fewer sizes and rounds; not for the record)" if res["quick"] else ""),
        "",
        f"Machine: {res['machine']}. Total run time {res['wall_s']:.0f} s.",
        "",
        "Each time is the median of interleaved rounds of one call of"
        " `safecobot.geometry.all_pairs_squared(P, U, method, out=buf)` on k random segments with end points"
        f" uniform in [-100, 100]^3 (seed {SEED} + k); every method fills the same (k, k) layout (upper triangle,"
        " zeros elsewhere). `qr` is our QR method (Alg. 3.1 evaluated branch-free, per-segment work hoisted);"
        " `ericson` is Ericson's ClosestPtSegmentSegment with the book's control flow (the thesis baseline);"
        " `ericson-modified` hoists S and |S|^2 per segment (Table 3.1); `ericson-branchless` is ours, Ericson"
        " given the same branch-free, vectorisable treatment as our QR kernel. It is the like-for-like baseline,"
        " and it shows how much of the QR speed-up comes from the evaluation strategy rather than from the"
        " method (the thesis' 25 % in C++ compared branchy code with branchy code).",
        "",
    ]
    lines += _block("Targets", t["targets"])
    lines += _block("Time per call and per pair (thesis Fig. 3.5)", t["time"])
    lines += _block("Time ratios (thesis Fig. 3.6)", t["ratio"])
    lines += _block(
        "Relative error of eq. 3.10 between QR and Ericson (thesis Fig. 3.7)",
        t["error"],
        f'Over all k(k-1)/2 pairs of each set; "min e > 0" is the smallest error among pairs that differ at'
        f" all. Thesis, 5000 segments: max 1.059e-8, min 1.11e-16, mean 4.87e-10. Here, k = {big['k']}:"
        f" max {big['error']['max']:.3g}, min {big['error']['min_nonzero']:.3g}, mean {big['error']['mean']:.3g}."
        " Eq. 3.9 is a difference of squares, so nearly touching pairs would lose their digits; our QR kernel"
        " recomputes those (result below 1e-6 of the pair's squared size, ~0.1 % of the pairs) by the exhaustive"
        " closest-point route, which is why its maximum error stays small. The remaining differences are"
        " mostly Ericson's: its normal equations lose ~eps/angle for nearly parallel pairs.",
    )
    lines += _block("Where the closest point lies (QR parallelogram)", t["where"])
    lines += _block(
        "Robot vs human, 7 x 10 capsules, per call from Python",
        t["pairwise"],
        "`pairwise` returns the (7, 10) signed-distance matrix, the closest pair, its closest points and the"
        " normal; the plain call allocates its `PairwiseResult`, `out=` refills one; `pairwise_packed` takes"
        " the two (k, 7) capsule tables instead of six arrays, and `PairwiseQuery.run` the query's own buffer"
        " (one argument). All forms are timed interleaved in one run after a warm-up."
        " coal: one `coal.distance` per pair on prepared `coal.Capsule` objects, in a Python loop;"
        " Pinocchio: `computeDistances(geometry_model, geometry_data)` over 70 collision pairs. Both need the"
        " capsules as poses (a rotation taking z to the axis, and the midpoint), prepared outside the timed"
        " call; `pairwise` takes the end points directly."
        f" Largest difference of our matrix from coal's: {pw['max_abs_diff_vs_coal']:.1e} m. Each array"
        " argument costs a call about 0.1 µs before the kernel runs (type test and unboxing), which is what"
        " separates the six-array form from the packed and query forms.",
    )
    lines += [f"![{name}](img/{name})" for name in figures]
    return "\n".join(lines)


def save_figures(sweep: list[dict], folders: list[Path]) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = [r["k"] for r in sweep]
    names = []
    fig, ax = plt.subplots(figsize=(6, 4))
    for m in METHODS:
        ax.loglog(k, [r["time_s"][m] for r in sweep], "o-", label=m)
    ax.set(xlabel="number of segments k", ylabel="time per all-pairs call [s]", title="All pairs (cf. Fig. 3.5)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    names.append(("bench-capsules-time.png", fig))
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, label in (
        ("ericson_over_qr", "Ericson / QR"),
        ("modified_over_qr", "modified Ericson / QR"),
        ("ericson_over_modified", "Ericson / modified Ericson"),
        ("branchless_over_qr", "branch-free Ericson / QR"),
    ):
        ax.semilogx(k, [r[key] for r in sweep], "o-", label=label)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set(xlabel="number of segments k", ylabel="time ratio", title="Time ratios (cf. Fig. 3.6)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    names.append(("bench-capsules-ratio.png", fig))
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(k, [r["error"]["mean"] for r in sweep], "o-", label="mean")
    ax.loglog(k, [r["error"]["max"] for r in sweep], "s--", label="max")
    ax.set(xlabel="number of segments k", ylabel="relative error, eq. 3.10", title="QR vs Ericson (cf. Fig. 3.7)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    names.append(("bench-capsules-error.png", fig))
    for folder in folders:
        folder.mkdir(parents=True, exist_ok=True)
        for name, f in names:
            f.savefig(folder / name, dpi=110, bbox_inches="tight")
    for _, f in names:
        plt.close(f)
    return [n for n, _ in names]


def _print(console: Console, title: str, header: list[str], rows: list[list[str]]) -> None:
    table = Table(*header, title=title)
    for r in rows:
        table.add_row(*[c.replace("**", "") for c in r])
    console.print(table)


def _block(title: str, table: tuple, intro: str | None = None) -> list[str]:
    """Lines of one markdown subsection: heading, optional paragraph, table."""
    return [f"### {title}", "", *([intro, ""] if intro else []), markdown_table(*table), ""]


def run(quick: bool, markdown: Path, out: Path) -> dict:
    """Run the suite, print and record it; return the JSON-able results.

    Parameters
    ----------
    quick : bool
        Four sizes up to k = 1000 and few rounds (a smoke run, well under a minute).
    markdown : Path
        Markdown file whose "capsules" section is replaced; figures also go to ``img/`` beside it.
    out : Path
        Folder for the figures (and, written by the CLI, the JSON results).
    """
    t0 = time.perf_counter()
    console = Console()
    if not console.is_terminal:
        console = Console(width=200)
    res: dict = {
        "command": COMMAND + (" --quick" if quick else ""),
        "quick": bool(quick),
        "machine": machine_description(),
    }
    console.print(f"[bold]{res['command']}[/bold] on {res['machine']}")
    res["sweep"] = all_pairs_sweep(QUICK_SIZES if quick else SIZES, quick, console)
    res["where_k"] = 500 if quick else 2000
    res["where"] = where_frequencies(res["where_k"])
    res["pairwise"] = pairwise_comparison(rounds=5 if quick else 30)
    res["targets"] = evaluate_targets(res)
    markdown = Path(markdown)
    res["figures"] = save_figures(res["sweep"], [Path(out), markdown.parent / "img"])
    res["wall_s"] = time.perf_counter() - t0
    t = tables(res)
    for key, title in (
        ("time", "All pairs: time (Fig. 3.5)"),
        ("ratio", "Ratios (Fig. 3.6)"),
        ("error", "Eq. 3.10 error (Fig. 3.7)"),
        ("where", "Closest-point regions"),
        ("pairwise", "7 x 10 robot-human call"),
        ("targets", "Targets"),
    ):
        _print(console, title, *t[key])
    for tg in res["targets"]:
        if tg["met"] is False:
            console.print(f"[red]TARGET MISSED[/red]: {tg['target']}: {tg['measured']}")
    write_section(markdown, "capsules", markdown_body(res, res["figures"]))
    return res
