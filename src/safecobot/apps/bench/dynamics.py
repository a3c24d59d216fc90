"""``safecobot bench dynamics``: mass matrix, Christoffel symbols and the dynamics API vs Pinocchio.

Five parts, each measured side by side in this process (interleaved rounds after a warm-up,
medians; see :mod:`._timing`):

1. GDAHJ vs our CRBA vs ``pin.crba`` on random chains of 2..40 DoF (thesis Figs. 5.4 and 5.5):
   kernel-loop times (many evaluations inside one compiled loop, no Python dispatch; unlike the
   thesis' C++ loop ours include the forward kinematics, which both methods need), per-call
   times from Python, the crossover, the error of eq. 5.32 and the relative error vs Pinocchio.
2. ``christoffel`` (plain call and ``out=``) vs the Pinocchio route (n ``computeCoriolisMatrix``
   calls) at 5, 7, 15, 30 DoF.
3. ``christoffel`` vs a symbolic Lagrangian generated with sympy for the thesis' 5-DoF robot
   (Table 5.2): generation time, per-call time, error of eq. 5.49.
4. Per-call time of the public dynamics API for iiwa14 and a 30-DoF chain next to Pinocchio.
5. Every public kinematics and dynamics function for iiwa14: the plain call (which allocates its
   result) next to its preallocated ``out=`` form.

The run ends with its targets, each PASS or FAIL as measured.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import track
from rich.table import Table

from ... import dynamics as dyn
from ... import kinematics as kin
from ...dynamics._christoffel_kernels import christoffel_loop
from ...dynamics._mass_kernels import crba_loop, crba_trig_loop, gdahj_frames_loop, gdahj_loop
from ...kinematics import jacobian
from ...robots import RobotModel, christoffel_5dof, iiwa14, random_chain
from . import _pinocchio as pinref
from ._metrics import christoffel_error, crossover, mass_matrix_error, rel_err
from ._report import machine_description, markdown_table, write_section
from ._symbolic import compile_with_numba, generate_christoffel
from ._timing import compare, fmt_time

COMMAND = "safecobot bench dynamics"
#: Seed of every random chain (``random_chain(n, SEED)``) and of the joint positions.
SEED = 0
#: Evaluations per kernel-loop call: enough that the ~1 µs dispatch of the loop itself is noise.
KERNEL_COUNT = 200
CHRISTOFFEL_SIZES = (5, 7, 15, 30)
#: Random configurations per robot for the error figures (the maximum is reported).
ERROR_SAMPLES = 5

# Targets.
MASS_IIWA_MAX_RATIO = 1.5
MASS_30_MAX_RATIO = 1.0
CHRISTOFFEL_7_MIN_SPEEDUP = 12.0
#: Largest allowed time of a plain call over its preallocated (out=) form.
PLAIN_OVER_OUT_MAX = 2.0
CROSSOVER_MAX_DOF = 13
AGREEMENT_MAX_REL = 1e-10


def _configs(n: int, count: int, salt: int) -> np.ndarray:
    """``count`` joint configurations, uniform in [-pi, pi]^n, reproducible per (n, salt)."""
    return np.random.default_rng([SEED, n, salt]).uniform(-np.pi, np.pi, (count, n))


def _progress(items, description: str, console: Console):
    """Iterate over ``items`` with a progress bar on a terminal, or one line per item otherwise."""
    items = list(items)
    if console.is_terminal:
        yield from track(items, description=description, console=console, transient=True)
        return
    for k, item in enumerate(items, 1):
        console.print(f"{description}: {k}/{len(items)} ({getattr(item, 'name', item)})")
        yield item


def _kernel_time(loop, packed: np.ndarray, q: np.ndarray, buf: np.ndarray) -> Callable[[], object]:
    """Zero-argument callable running ``KERNEL_COUNT`` evaluations of a compiled loop."""
    return lambda: loop(packed, q, buf, KERNEL_COUNT)


# --------------------------------------------------------------------------- 1. mass matrix sweep
def mass_matrix_sweep(sizes, rounds: int, console: Console) -> dict:
    """GDAHJ / CRBA kernel and per-call times, pin.crba per-call times and errors per DoF."""
    rows = []
    for n in _progress(sizes, "mass matrix sweep, DoF", console):
        m = random_chain(n, SEED)
        model, data = pinref.pinocchio_model(m)
        q = _configs(n, 1, 0)[0]
        M = np.empty((n, n))
        pin_crba = _pin().crba
        t = compare(
            {
                "gdahj_kernel": _kernel_time(gdahj_loop, m.packed, q, M),
                "crba_kernel": _kernel_time(crba_loop, m.packed, q, M),
                "gdahj_thesis": _kernel_time(gdahj_frames_loop, m.packed, q, M),
                "crba_thesis": _kernel_time(crba_trig_loop, m.packed, q, M),
                "gdahj_call": partial(dyn.mass_matrix, m, q, method="gdahj"),
                "crba_call": partial(dyn.mass_matrix, m, q, method="crba"),
                "pin_call": partial(pin_crba, model, data, q),
            },
            rounds=rounds,
        )
        e532 = err_gdahj = err_crba = 0.0
        for qe in _configs(n, ERROR_SAMPLES, 1):
            A_g, A_c = dyn.mass_matrix(m, qe, method="gdahj"), dyn.mass_matrix(m, qe, method="crba")
            A_p = pinref.pin_mass_matrix(model, data, qe)
            e532 = max(e532, mass_matrix_error(A_c, A_g))
            err_gdahj = max(err_gdahj, rel_err(A_g, A_p))
            err_crba = max(err_crba, rel_err(A_c, A_p))
        rows.append(
            {
                "n": n,
                "gdahj_kernel_s": t["gdahj_kernel"] / KERNEL_COUNT,
                "crba_kernel_s": t["crba_kernel"] / KERNEL_COUNT,
                "gdahj_thesis_s": t["gdahj_thesis"] / KERNEL_COUNT,
                "crba_thesis_s": t["crba_thesis"] / KERNEL_COUNT,
                "gdahj_call_s": t["gdahj_call"],
                "crba_call_s": t["crba_call"],
                "pin_crba_call_s": t["pin_call"],
                "error_eq532": e532,
                "rel_err_gdahj_vs_pin": err_gdahj,
                "rel_err_crba_vs_pin": err_crba,
            }
        )
    col = {k: [r[k] for r in rows] for k in rows[0]}
    return {
        "rows": rows,
        "crossover_kernel": crossover(col["n"], col["gdahj_kernel_s"], col["crba_kernel_s"]),
        "crossover_thesis": crossover(col["n"], col["gdahj_thesis_s"], col["crba_thesis_s"]),
        "crossover_call": crossover(col["n"], col["gdahj_call_s"], col["crba_call_s"]),
        "crossover_vs_pin_call": crossover(col["n"], col["gdahj_call_s"], col["pin_crba_call_s"]),
    }


# --------------------------------------------------------------------------- 2. Christoffel vs Pinocchio
def christoffel_vs_pinocchio(sizes, rounds: int, console: Console) -> list[dict]:
    """Recursive Christoffel symbols (Python call and kernel loop) vs the Pinocchio route."""
    rows = []
    for n in _progress(sizes, "christoffel vs Pinocchio, DoF", console):
        m = random_chain(n, SEED)
        model, data = pinref.pinocchio_model(m)
        route = pinref.christoffel_route(model, data)
        q = _configs(n, 1, 2)[0]
        G = np.empty((n, n, n))
        G_out = np.empty((n, n, n))
        t = compare(
            {
                "kernel": _kernel_time(christoffel_loop, m.packed, q, G),
                "call": partial(dyn.christoffel, m, q),
                "call_out": partial(dyn.christoffel, m, q, out=G_out),
                "pin_route": partial(route, q),
            },
            rounds=rounds,
        )
        err = max(rel_err(dyn.christoffel(m, qe), route(qe)) for qe in _configs(n, ERROR_SAMPLES, 3))
        rows.append(
            {
                "n": n,
                "kernel_s": t["kernel"] / KERNEL_COUNT,
                "call_s": t["call"],
                "call_out_s": t["call_out"],
                "pin_route_s": t["pin_route"],
                "speedup": t["pin_route"] / t["call"],
                "speedup_out": t["pin_route"] / t["call_out"],
                "rel_err_vs_pin": err,
            }
        )
    return rows


# --------------------------------------------------------------------------- 3. symbolic Lagrangian
def _first_links(m: RobotModel, k: int) -> RobotModel:
    """The chain made of the first ``k`` links of ``m`` (a smaller symbolic robot for --quick)."""
    return RobotModel.from_dh(
        m.alpha[:k], m.a[:k], m.d[:k], m.mass[:k], m.com[:k], m.inertia[:k], name=f"{m.name}-first{k}"
    )


def symbolic_comparison(quick: bool, rounds: int, console: Console) -> dict:
    """Our christoffel vs the sympy-generated symbolic-Lagrangian function (thesis Table 5.2).

    The generated function is timed as lambdify makes it (interpreted Python over ``math``, the
    analogue of MATLAB running its generated .m file) and, in the full run, also compiled with
    Numba, so that a compiled recursion is also compared with compiled symbolic code.
    """
    robot = christoffel_5dof()
    if quick:
        robot = _first_links(robot, 3)
    console.print(f"generating the symbolic Lagrangian Christoffel function for {robot.name} ({robot.n} DoF) ...")
    sym = generate_christoffel(robot)
    n = robot.n
    res = {"robot": robot.name, "n": n, "generation_s": sym.generation_s, "source_bytes": len(sym.source.encode())}
    q = _configs(n, 1, 4)[0]
    G = np.empty((n, n, n))
    candidates: dict[str, Callable[[], object]] = {
        "ours": lambda: dyn.christoffel(robot, q),
        "symbolic": lambda: sym(q, G),
    }
    if not quick:  # a minute of LLVM time for the 5-DoF source: full run only
        t0 = time.perf_counter()
        compiled = compile_with_numba(sym)
        compiled(q, G)
        res["numba_compile_s"] = time.perf_counter() - t0
        candidates["symbolic_numba"] = lambda: compiled(q, G)
    t = compare(candidates, rounds=rounds)
    res["ours_call_s"] = t["ours"]
    res["symbolic_call_s"] = t["symbolic"]
    res["speedup"] = t["symbolic"] / t["ours"]
    if "symbolic_numba" in t:
        res["symbolic_numba_call_s"] = t["symbolic_numba"]
        res["speedup_vs_numba"] = t["symbolic_numba"] / t["ours"]
    configs = _configs(n, 10, 5)
    res["error_eq549"] = max(christoffel_error(dyn.christoffel(robot, qe), sym(qe)) for qe in configs)
    res["rel_err"] = max(rel_err(dyn.christoffel(robot, qe), sym(qe)) for qe in configs)
    return res


# --------------------------------------------------------------------------- 4. per-call API
def _api_pairs(m: RobotModel):
    """name -> (safecobot callable, Pinocchio callable, label of the Pinocchio call, error check)."""
    pin = _pin()
    model, data = pinref.pinocchio_model(m)
    route = pinref.christoffel_route(model, data)
    fid = model.getFrameId(pinref.TCP_FRAME)
    world = pin.LOCAL_WORLD_ALIGNED
    q, qd, qdd = _configs(m.n, 3, 6)
    pairs = {
        "mass_matrix": (
            lambda: dyn.mass_matrix(m, q),
            lambda: pin.crba(model, data, q),
            "pin.crba",
            lambda: rel_err(dyn.mass_matrix(m, q), pinref.pin_mass_matrix(model, data, q)),
        ),
        "christoffel": (
            lambda: dyn.christoffel(m, q),
            lambda: route(q),
            "pin route (n x computeCoriolisMatrix)",
            lambda: rel_err(dyn.christoffel(m, q), route(q)),
        ),
        "coriolis_matrix": (
            lambda: dyn.coriolis_matrix(m, q, qd),
            lambda: pin.computeCoriolisMatrix(model, data, q, qd),
            "pin.computeCoriolisMatrix",
            lambda: rel_err(dyn.coriolis_matrix(m, q, qd), pin.computeCoriolisMatrix(model, data, q, qd)),
        ),
        "inverse_dynamics": (
            lambda: dyn.inverse_dynamics(m, q, qd, qdd),
            lambda: pin.rnea(model, data, q, qd, qdd),
            "pin.rnea",
            lambda: rel_err(dyn.inverse_dynamics(m, q, qd, qdd), pin.rnea(model, data, q, qd, qdd)),
        ),
        "jacobian": (
            lambda: jacobian(m, q),
            lambda: pin.computeFrameJacobian(model, data, q, fid, world),
            "pin.computeFrameJacobian (LOCAL_WORLD_ALIGNED, incl. FK)",
            lambda: rel_err(jacobian(m, q), pin.computeFrameJacobian(model, data, q, fid, world)),
        ),
    }
    return pairs


def api_per_call(robots, rounds: int, console: Console) -> list[dict]:
    """Per-call times of the public API and its Pinocchio counterparts, all pairs interleaved."""
    rows = []
    for m in _progress(robots, "per-call API", console):
        pairs = _api_pairs(m)
        cands = {}
        for name, (ours, theirs, _, _) in pairs.items():
            cands[name] = ours
            cands["pin:" + name] = theirs
        t = compare(cands, rounds=rounds)
        for name, (_, _, label, check) in pairs.items():
            rows.append(
                {
                    "robot": m.name,
                    "n": m.n,
                    "function": name,
                    "pinocchio": label,
                    "ours_s": t[name],
                    "pin_s": t["pin:" + name],
                    "time_ratio": t[name] / t["pin:" + name],
                    "rel_err_vs_pin": check(),
                }
            )
    return rows


# --------------------------------------------------------------------------- 5. plain vs out=
def _call_pairs(m: RobotModel) -> dict[str, tuple[Callable[[], object], Callable[[], object] | None]]:
    """Every public kinematics and dynamics function: (plain call, out= call or None without one)."""
    n = m.n
    q, qd, qdd = _configs(n, 3, 7)
    tau = dyn.inverse_dynamics(m, q, qd, qdd)
    point = np.array([0.01, 0.02, 0.03])
    buf = {s: np.empty(s) for s in ((n, 4, 4), (4, 4), (len(m.capsules), 7), (6, n), (n, n), (n, n, n), (n,))}
    T, J = kin.tcp_pose_and_jacobian(m, q)
    R = T[:3, :3]
    quat = kin.quaternion_wxyz_from_matrix(R)
    return {
        "kinematics.link_frames": (lambda: kin.link_frames(m, q), lambda: kin.link_frames(m, q, out=buf[(n, 4, 4)])),
        "kinematics.tcp_pose": (lambda: kin.tcp_pose(m, q), lambda: kin.tcp_pose(m, q, out=buf[(4, 4)])),
        "kinematics.capsule_table": (
            lambda: kin.capsule_table(m, q),
            lambda: kin.capsule_table(m, q, out=buf[(len(m.capsules), 7)]),
        ),
        "kinematics.capsule_endpoints": (lambda: kin.capsule_endpoints(m, q), None),
        "kinematics.jacobian": (lambda: kin.jacobian(m, q), lambda: kin.jacobian(m, q, out=buf[(6, n)])),
        "kinematics.jacobian (link 4, point)": (
            lambda: kin.jacobian(m, q, 4, point),
            lambda: kin.jacobian(m, q, 4, point, out=buf[(6, n)]),
        ),
        "kinematics.tcp_pose_and_jacobian": (lambda: kin.tcp_pose_and_jacobian(m, q), None),
        "kinematics.pinv": (lambda: kin.pinv(J), None),
        "kinematics.dls": (lambda: kin.dls(J, 0.01), None),
        "kinematics.singular_values": (lambda: kin.singular_values(J), None),
        "kinematics.manipulability": (lambda: kin.manipulability(J), None),
        "kinematics.null_space_projector": (lambda: kin.null_space_projector(J), None),
        "kinematics.inverse (from the solution)": (lambda: kin.inverse(m, T, q), None),
        "kinematics.pose_error": (lambda: kin.pose_error(T, T), None),
        "kinematics.rotation_vector": (lambda: kin.rotation_vector(R), None),
        "kinematics.quaternion_wxyz_from_matrix": (lambda: kin.quaternion_wxyz_from_matrix(R), None),
        "kinematics.matrix_from_quaternion_wxyz": (lambda: kin.matrix_from_quaternion_wxyz(quat), None),
        "kinematics.quaternion_wxyz_multiply": (lambda: kin.quaternion_wxyz_multiply(quat, quat), None),
        "kinematics.quaternion_wxyz_conjugate": (lambda: kin.quaternion_wxyz_conjugate(quat), None),
        "kinematics.rotate_by_quaternion_wxyz": (lambda: kin.rotate_by_quaternion_wxyz(quat, point), None),
        "dynamics.mass_matrix": (lambda: dyn.mass_matrix(m, q), lambda: dyn.mass_matrix(m, q, out=buf[(n, n)])),
        "dynamics.mass_matrix (crba)": (
            lambda: dyn.mass_matrix(m, q, "crba"),
            lambda: dyn.mass_matrix(m, q, "crba", out=buf[(n, n)]),
        ),
        "dynamics.christoffel": (lambda: dyn.christoffel(m, q), lambda: dyn.christoffel(m, q, out=buf[(n, n, n)])),
        "dynamics.coriolis_matrix": (
            lambda: dyn.coriolis_matrix(m, q, qd),
            lambda: dyn.coriolis_matrix(m, q, qd, out=buf[(n, n)]),
        ),
        "dynamics.mass_matrix_derivative": (
            lambda: dyn.mass_matrix_derivative(m, q, qd),
            lambda: dyn.mass_matrix_derivative(m, q, qd, out=buf[(n, n)]),
        ),
        "dynamics.inverse_dynamics": (
            lambda: dyn.inverse_dynamics(m, q, qd, qdd),
            lambda: dyn.inverse_dynamics(m, q, qd, qdd, out=buf[(n,)]),
        ),
        "dynamics.gravity_torques": (
            lambda: dyn.gravity_torques(m, q),
            lambda: dyn.gravity_torques(m, q, out=buf[(n,)]),
        ),
        "dynamics.forward_dynamics": (
            lambda: dyn.forward_dynamics(m, q, qd, tau),
            lambda: dyn.forward_dynamics(m, q, qd, tau, out=buf[(n,)]),
        ),
    }


def plain_vs_out(m: RobotModel, rounds: int, console: Console) -> list[dict]:
    """Plain call and out= call of every public kinematics and dynamics function, interleaved.

    The functions with an ``out=`` form are timed together (each plain call beside its out= call);
    those without one, mostly numpy linear algebra whose BLAS threads would disturb the
    microsecond calls, in a second run.
    """
    console.print(f"plain calls vs out= calls, {m.name} ...")
    pairs = _call_pairs(m)
    with_out: dict[str, Callable[[], object]] = {}
    plain_only: dict[str, Callable[[], object]] = {}
    for name, (plain, out_call) in pairs.items():
        if out_call is None:
            plain_only[name] = plain
        else:
            with_out[name] = plain
            with_out[name + " out="] = out_call
    t = {**compare(with_out, rounds=rounds), **compare(plain_only, rounds=max(3, rounds // 4))}
    rows = []
    for name, (_, out_call) in pairs.items():
        out_s = t[name + " out="] if out_call is not None else None
        rows.append(
            {
                "robot": m.name,
                "function": name,
                "plain_s": t[name],
                "out_s": out_s,
                "plain_over_out": None if out_s is None else t[name] / out_s,
            }
        )
    return rows


# --------------------------------------------------------------------------- targets
#: CRBA/GDAHJ time ratios below this at the crossover are within run-to-run noise on a shared machine.
NOISE_MARGIN = 1.03


def _near_crossover(sweep: dict, setup: str) -> bool:
    """True when the CRBA/GDAHJ margin at the crossover of ``setup`` is within run-to-run noise."""
    margin = _crossover_margin(sweep, setup)
    return margin is not None and margin < NOISE_MARGIN


def _crossover_margin(sweep: dict, setup: str = "kernel") -> float | None:
    """CRBA/GDAHJ time ratio at the crossover size of ``setup`` ("kernel" or "thesis"), None without one."""
    xo = sweep[f"crossover_{setup}"]
    row = next((r for r in sweep["rows"] if r["n"] == xo), None)
    return None if row is None else row[f"crba_{setup}_s"] / row[f"gdahj_{setup}_s"]


def evaluate_targets(res: dict) -> list[dict]:
    """The targets, each with its measured value and PASS/FAIL (never adjusted)."""
    api = {(r["robot"], r["function"]): r for r in res["api"]}
    iiwa = api[("iiwa14", "mass_matrix")]["time_ratio"]
    chain30 = next(r for r in res["api"] if r["n"] == 30 and r["function"] == "mass_matrix")["time_ratio"]
    chr7_row = next(r for r in res["christoffel"] if r["n"] == 7)
    chr7, chr7_out = chr7_row["speedup"], chr7_row.get("speedup_out", chr7_row["speedup"])
    with_out = [r for r in res.get("plain_vs_out", []) if r["plain_over_out"] is not None]
    worst_plain = max(with_out, key=lambda r: r["plain_over_out"]) if with_out else None
    xo = res["mass_sweep"]["crossover_thesis"]
    margin = _crossover_margin(res["mass_sweep"], "thesis")
    errs = [("mass sweep GDAHJ", r["rel_err_gdahj_vs_pin"]) for r in res["mass_sweep"]["rows"]]
    errs += [("mass sweep CRBA", r["rel_err_crba_vs_pin"]) for r in res["mass_sweep"]["rows"]]
    errs += [(f"christoffel {r['n']} DoF", r["rel_err_vs_pin"]) for r in res["christoffel"]]
    errs += [(f"{r['function']} {r['robot']}", r["rel_err_vs_pin"]) for r in res["api"]]
    worst_where, worst = max(errs, key=lambda e: e[1])
    return [
        {
            "target": "mass_matrix(iiwa14) time / pin.crba time",
            "required": f"<= {MASS_IIWA_MAX_RATIO}",
            "measured": f"{iiwa:.2f}",
            "pass": bool(iiwa <= MASS_IIWA_MAX_RATIO),
        },
        {
            "target": "mass_matrix(30-DoF chain) time / pin.crba time",
            "required": f"<= {MASS_30_MAX_RATIO}",
            "measured": f"{chain30:.2f}",
            "pass": bool(chain30 <= MASS_30_MAX_RATIO),
        },
        {
            "target": "christoffel speed-up over the Pinocchio route, 7 DoF (plain call; out= must be faster still)",
            "required": f">= {CHRISTOFFEL_7_MIN_SPEEDUP:g}x",
            "measured": f"{chr7:.1f}x (out= {chr7_out:.1f}x)",
            "pass": bool(chr7 >= CHRISTOFFEL_7_MIN_SPEEDUP and chr7_out >= chr7),
        },
        {
            "target": "GDAHJ faster than our CRBA from n DoF on (thesis set-up: kernel loops, kinematics excluded)",
            "required": f"n <= {CROSSOVER_MAX_DOF}",
            "measured": "never" if xo is None else f"n = {xo} (CRBA/GDAHJ time {margin:.3f} there)",
            "pass": bool(xo is not None and xo <= CROSSOVER_MAX_DOF),
        },
        {
            "target": "plain call / out= call, every kinematics and dynamics function with out= (iiwa14)",
            "required": f"<= {PLAIN_OVER_OUT_MAX:g}x",
            "measured": "not measured"
            if worst_plain is None
            else f"worst {worst_plain['plain_over_out']:.2f}x ({worst_plain['function']})",
            "pass": bool(worst_plain is not None and worst_plain["plain_over_out"] <= PLAIN_OVER_OUT_MAX),
        },
        {
            "target": "max relative error vs Pinocchio (all comparisons)",
            "required": f"<= {AGREEMENT_MAX_REL:g}",
            "measured": f"{worst:.1e} ({worst_where})",
            "pass": bool(worst <= AGREEMENT_MAX_REL),
        },
    ]


# --------------------------------------------------------------------------- figures
def save_figures(sweep: dict, dirs: list[Path]) -> list[str]:
    """Fig. 5.4 (time vs DoF) and Fig. 5.5 (error vs DoF) analogues, as PNG in every folder of ``dirs``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sweep["rows"]
    n = [r["n"] for r in rows]
    us = lambda k: [r[k] * 1e6 for r in rows]  # tiny local helper  # noqa: E731
    names = []

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.4))
    ax.plot(n, us("gdahj_thesis_s"), "o-", color="C0", label="GDAHJ, thesis set-up (kinematics excluded)")
    ax.plot(n, us("crba_thesis_s"), "s-", color="C1", label="CRBA (ours), thesis set-up")
    ax.plot(n, us("gdahj_kernel_s"), "o--", color="C0", alpha=0.5, label="GDAHJ, kinematics included")
    ax.plot(n, us("crba_kernel_s"), "s--", color="C1", alpha=0.5, label="CRBA (ours), kinematics included")
    for key, ls in (("crossover_thesis", "-"), ("crossover_kernel", "--")):
        if sweep[key] is not None:
            ax.axvline(sweep[key], color="grey", lw=0.8, ls=ls)
    ax.set(
        xlabel="DoF",
        ylabel="time per evaluation [µs]",
        title="Compiled kernels (cf. thesis Fig. 5.4); lines: crossovers",
    )
    bx.plot(n, us("gdahj_call_s"), "o-", color="C0", label="GDAHJ mass_matrix()")
    bx.plot(n, us("crba_call_s"), "s-", color="C1", label="CRBA mass_matrix(method='crba')")
    bx.plot(n, us("pin_crba_call_s"), "^-", color="C2", label="pin.crba")
    bx.set(xlabel="DoF", ylabel="time per call [µs]", title="Calls from Python")
    for axis in (ax, bx):
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    names.append(_save(fig, dirs, "bench-dynamics-mass-time.png"))

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.semilogy(n, [r["error_eq532"] for r in rows], "o-", label="GDAHJ vs CRBA, eq. 5.32 [kg m²]")
    ax.semilogy(n, [r["rel_err_gdahj_vs_pin"] for r in rows], "s--", label="GDAHJ vs Pinocchio, relative")
    ax.semilogy(n, [r["rel_err_crba_vs_pin"] for r in rows], "^:", label="CRBA vs Pinocchio, relative")
    ax.set(xlabel="DoF", ylabel="error", title="Mass matrix: numerical error (cf. thesis Fig. 5.5)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    names.append(_save(fig, dirs, "bench-dynamics-mass-error.png"))
    plt.close("all")
    return names


def _save(fig, dirs: list[Path], name: str) -> str:
    for d in dirs:
        d.mkdir(parents=True, exist_ok=True)
        fig.savefig(d / name, dpi=110)
    return name


# --------------------------------------------------------------------------- report
def _from(n: int | None) -> str:
    return "never (not ahead at the largest size)" if n is None else f"{n} DoF"


def _sci(x: float) -> str:
    return f"{x:.1e}"


def tables(res: dict) -> dict[str, tuple[list[str], list[list[str]]]]:
    """Every table of the report as (header, rows) of strings, shared by the console and markdown."""
    out = {}
    out["targets"] = (
        ["target", "required", "measured", "result"],
        [[t["target"], t["required"], t["measured"], "PASS" if t["pass"] else "**FAIL**"] for t in res["targets"]],
    )
    out["mass"] = (
        [
            "DoF",
            "GDAHJ (thesis set-up)",
            "CRBA (thesis set-up)",
            "CRBA/GDAHJ",
            "GDAHJ kernel",
            "CRBA kernel",
            "CRBA/GDAHJ",
            "GDAHJ call",
            "CRBA call",
            "pin.crba call",
            "pin.crba/GDAHJ call",
            "e (5.32)",
            "rel. err GDAHJ vs pin",
            "rel. err CRBA vs pin",
        ],
        [
            [
                str(r["n"]),
                fmt_time(r["gdahj_thesis_s"]),
                fmt_time(r["crba_thesis_s"]),
                f"{r['crba_thesis_s'] / r['gdahj_thesis_s']:.2f}",
                fmt_time(r["gdahj_kernel_s"]),
                fmt_time(r["crba_kernel_s"]),
                f"{r['crba_kernel_s'] / r['gdahj_kernel_s']:.2f}",
                fmt_time(r["gdahj_call_s"]),
                fmt_time(r["crba_call_s"]),
                fmt_time(r["pin_crba_call_s"]),
                f"{r['pin_crba_call_s'] / r['gdahj_call_s']:.2f}",
                _sci(r["error_eq532"]),
                _sci(r["rel_err_gdahj_vs_pin"]),
                _sci(r["rel_err_crba_vs_pin"]),
            ]
            for r in res["mass_sweep"]["rows"]
        ],
    )
    out["christoffel"] = (
        [
            "DoF",
            "christoffel kernel",
            "christoffel call",
            "christoffel(out=) call",
            "Pinocchio route call",
            "speed-up (route/call)",
            "speed-up (route/out= call)",
            "rel. err vs pin",
        ],
        [
            [
                str(r["n"]),
                fmt_time(r["kernel_s"]),
                fmt_time(r["call_s"]),
                fmt_time(r["call_out_s"]),
                fmt_time(r["pin_route_s"]),
                f"{r['speedup']:.1f}x",
                f"{r['speedup_out']:.1f}x",
                _sci(r["rel_err_vs_pin"]),
            ]
            for r in res["christoffel"]
        ],
    )
    s = res["symbolic"]
    rows = [
        [
            "symbolic Lagrangian (sympy lambdify, cse)",
            fmt_time(s["generation_s"]),
            f"{s['source_bytes']:,}",
            fmt_time(s["symbolic_call_s"]),
            f"{s['speedup']:.1f}x",
        ]
    ]
    if "symbolic_numba_call_s" in s:
        rows.append(
            [
                "same source and unpacking compiled with numba.njit (generation + compile)",
                fmt_time(s["generation_s"] + s["numba_compile_s"]),
                f"{s['source_bytes']:,}",
                fmt_time(s["symbolic_numba_call_s"]),
                f"{s['speedup_vs_numba']:.1f}x",
            ]
        )
    rows.append(["recursive (safecobot christoffel)", "-", "-", fmt_time(s["ours_call_s"]), "1.0x"])
    out["symbolic"] = (
        ["method", "generation time", "generated source [bytes]", "time per call", "its time / recursive time"],
        rows,
    )
    out["api"] = (
        ["robot", "function", "safecobot", "Pinocchio", "Pinocchio call", "time ratio (ours/pin)", "rel. err vs pin"],
        [
            [
                r["robot"],
                r["function"],
                fmt_time(r["ours_s"]),
                fmt_time(r["pin_s"]),
                r["pinocchio"],
                f"{r['time_ratio']:.2f}",
                _sci(r["rel_err_vs_pin"]),
            ]
            for r in res["api"]
        ],
    )
    out["plain_vs_out"] = (
        ["robot", "function", "plain call", "out= call", "plain / out="],
        [
            [
                r["robot"],
                r["function"],
                fmt_time(r["plain_s"]),
                "-" if r["out_s"] is None else fmt_time(r["out_s"]),
                "-" if r["plain_over_out"] is None else f"{r['plain_over_out']:.2f}x",
            ]
            for r in res.get("plain_vs_out", [])
        ],
    )
    return out


def markdown_body(res: dict, figures: list[str]) -> str:
    """The "dynamics" section of docs/benchmarks.md."""
    t = tables(res)
    sw, s = res["mass_sweep"], res["symbolic"]
    quick = " --quick" if res["quick"] else ""
    lines = [
        "## Dynamics",
        "",
        f"Command: `{COMMAND}{quick}`"
        + (
            " (quick smoke run: fewer sizes and rounds, 3-DoF symbolic robot; not for the record)"
            if res["quick"]
            else ""
        ),
        "",
        f"Machine: {res['machine']}. Total run time {res['wall_s']:.0f} s.",
        "",
        "Times are medians of interleaved rounds; a *call* is one call from Python of the public function"
        " (plain call, allocating its result) or of the Pinocchio binding; a *kernel* time is one"
        f" evaluation inside a compiled loop of {KERNEL_COUNT} (no Python dispatch) that includes the"
        " kinematics each method needs (world frames for GDAHJ, cos/sin for CRBA). The *thesis set-up*"
        " times, like the thesis' C++ loop, exclude them: frames and cos/sin are computed once before the"
        " loop. Random chains are"
        f" `random_chain(n, {SEED})`; errors are the maximum over {ERROR_SAMPLES} random configurations.",
        "",
        "### Targets",
        "",
        markdown_table(*t["targets"]),
        "",
        "### Mass matrix: GDAHJ vs CRBA vs Pinocchio (thesis Figs. 5.4, 5.5)",
        "",
        f"In the thesis' set-up (kinematics excluded) GDAHJ is faster than our CRBA from"
        f" **{_from(sw['crossover_thesis'])}** on; the thesis' C++ benchmark found 13 DoF. With each method's"
        f" kinematics included it is faster from {_from(sw['crossover_kernel'])} (kernel loops) and from"
        f" {_from(sw['crossover_call'])} calling from Python, and faster than `pin.crba` from"
        f' {_from(sw["crossover_vs_pin_call"])} (calls from Python); "from" means at that size and every larger'
        " one measured."
        + "".join(
            f" At the {label} crossover the margin is within run-to-run noise (CRBA/GDAHJ"
            f" {_crossover_margin(sw, setup):.3f}), so it can move by a DoF or two between runs."
            for setup, label in (("thesis", "thesis-set-up"), ("kernel", "kernel-loop"))
            if _near_crossover(sw, setup)
        )
        + " `pin.crba` fills only the upper triangle; our calls return the full symmetric matrix."
        " e (5.32) is absolute [kg m²], the Pinocchio columns are norm-wise relative errors.",
        "",
        markdown_table(*t["mass"]),
        "",
    ]
    lines += [f"![{name}](img/{name})" for name in figures]
    lines += [
        "",
        "### Christoffel symbols: recursive vs the Pinocchio route",
        "",
        "The Pinocchio route is n calls of `computeCoriolisMatrix` with unit velocities, symmetrised."
        " The plain call allocates the (n, n, n) result; the `out=` call fills a preallocated one.",
        "",
        markdown_table(*t["christoffel"]),
        "",
        f"### Christoffel symbols: recursive vs symbolic Lagrangian ({s['n']} DoF, thesis Table 5.2)",
        "",
        f"Robot `{s['robot']}` (`christoffel_5dof()`{', first 3 links' if res['quick'] else ''}: the thesis' test"
        " robot; links 1 and 4 carry the triangle-repaired inertias, see its docstring). The symbolic function"
        " is M = sum m Jv^T Jv + Jw^T I Jw built in sympy, differentiated exactly (eq. 5.36, unique entries"
        " i <= j) over its common subexpressions and generated with `sympy.lambdify`; its time includes"
        " unpacking into the (n, n, n) array, as the reference did; our call includes forward kinematics and"
        " Python dispatch (the reference handed the recursion precomputed transforms). The Numba row compiles"
        " the same generated source, so compiled code meets compiled code. The thesis reports the recursion 4.6x"
        " faster than MATLAB's optimised symbolic function, whose generation took 8 days, and an error"
        f" (eq. 5.49) of 2.2e-14. Here: error (eq. 5.49) **{s['error_eq549']:.1e}** (norm-wise relative"
        f" {s['rel_err']:.1e}), maximum over 10 random configurations.",
        "",
        markdown_table(*t["symbolic"]),
        "",
        "### Per-call time of the dynamics API vs Pinocchio",
        "",
        markdown_table(*t["api"]),
        "",
        "### Plain calls vs preallocated (out=) calls",
        "",
        "Every public function of `safecobot.kinematics` and `safecobot.dynamics` for iiwa14. The plain call"
        " allocates its result; the `out=` form fills a buffer the caller keeps. The functions with an `out=`"
        " form are timed in one interleaved run, each plain call beside its `out=` call (the difference is the"
        " allocation of the result array, about 0.2-0.3 µs); those without one show their plain call only,"
        " timed in a second run.",
        "",
        markdown_table(*t["plain_vs_out"]),
    ]
    return "\n".join(lines)


def print_tables(res: dict, console: Console) -> None:
    """The report's tables on the console."""
    titles = {
        "mass": "Mass matrix sweep",
        "christoffel": "Christoffel vs Pinocchio route",
        "symbolic": "Christoffel vs symbolic Lagrangian",
        "api": "Per-call API vs Pinocchio",
        "plain_vs_out": "Plain calls vs out= calls",
        "targets": "Targets",
    }  # targets last, where the eye lands after the run
    t = tables(res)
    for key, title in titles.items():
        _print(console, title, *t[key])


def _print(console: Console, title: str, header: list[str], rows: list[list[str]]) -> None:
    table = Table(title=title)
    for h in header:
        table.add_column(h)
    for r in rows:
        table.add_row(*[c.replace("**", "") for c in r])
    console.print(table)


# --------------------------------------------------------------------------- entry point
def _pin():
    import pinocchio

    return pinocchio


def run(quick: bool, markdown: Path, out: Path) -> dict:
    """Run the suite, print and record it; return the JSON-able results.

    Parameters
    ----------
    quick : bool
        Fewer sizes and rounds and a 3-DoF symbolic robot (a smoke run, well under a minute).
    markdown : Path
        Markdown file whose "dynamics" section is replaced; figures go to ``img/`` beside it.
    out : Path
        Folder for the figures (and, written by the CLI, the JSON results).
    """
    t0 = time.perf_counter()
    console = Console()
    if not console.is_terminal:  # logs and CI: do not squeeze the wide tables into 80 columns
        console = Console(width=200)
    rounds = 5 if quick else 40
    sizes = (2, 5, 10, 13, 16, 20, 30, 40) if quick else range(2, 41)
    res: dict = {
        "command": COMMAND + (" --quick" if quick else ""),
        "quick": bool(quick),
        "machine": machine_description(),
    }
    console.print(f"[bold]{res['command']}[/bold] on {res['machine']}")
    res["mass_sweep"] = mass_matrix_sweep(sizes, rounds, console)
    console.print(f"mass matrix sweep done ({len(res['mass_sweep']['rows'])} sizes)")
    res["christoffel"] = christoffel_vs_pinocchio(CHRISTOFFEL_SIZES, rounds, console)
    res["symbolic"] = symbolic_comparison(quick, rounds, console)
    res["api"] = api_per_call((iiwa14(), random_chain(30, SEED)), rounds, console)
    res["plain_vs_out"] = plain_vs_out(iiwa14(), rounds, console)
    res["targets"] = evaluate_targets(res)
    markdown = Path(markdown)
    res["figures"] = save_figures(res["mass_sweep"], [Path(out), markdown.parent / "img"])
    res["wall_s"] = time.perf_counter() - t0
    print_tables(res, console)
    write_section(markdown, "dynamics", markdown_body(res, res["figures"]))
    return res
