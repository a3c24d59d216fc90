"""Whole runs of one method on a planar world and the search for its largest safe step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._kernel_call import CONST_VEC, FLOAT, INT, OUT1, OUT2, VEC, Kernel
from ...errors import InputValueError
from . import _kernels as K
from .potentials import PotentialParams
from .world import PlanarWorld

# q0, world, params, method, alpha, beta, tol, max_iter, record, Q, C, D
_RUN = Kernel(K.run_method, VEC, CONST_VEC, VEC, INT, FLOAT, FLOAT, FLOAT, INT, INT, OUT2, OUT1, OUT2)

METHODS = {
    "newton": K.METHOD_NEWTON,
    "gd": K.METHOD_GD,
    "momentum": K.METHOD_MOMENTUM,
    "newton_unit": K.METHOD_NEWTON_UNIT,
    "gd_unit": K.METHOD_GD_UNIT,
}
#: Names of the run outcomes of ``_kernels.run_method`` (how a run ended, not kernel status codes).
OUTCOMES = {K.RUN_REACHED: "reached", K.RUN_CAPPED: "capped", K.RUN_UNSAFE: "unsafe", K.RUN_NONFINITE: "non-finite"}


@dataclass(frozen=True)
class RunResult:
    """One run: iterations, status ('reached', 'capped', 'unsafe', 'non-finite'), smallest
    clearance rho - rho0 met over the run [m], final tip error [m] and, if recorded, the joint
    positions Q (k+1, n), clearance per iteration C (k+1,) and last-link distances rho - rho0 to
    each circle D (k+1, m)."""

    method: str
    alpha: float
    iterations: int
    status: str
    min_clearance: float
    final_error: float
    Q: np.ndarray
    C: np.ndarray
    D: np.ndarray


def run(
    world: PlanarWorld,
    method: str,
    alpha: float,
    params: PotentialParams | None = None,
    tol: float = 0.02,
    max_iter: int = 1000,
    beta: float = 0.9,
    record: bool = False,
) -> RunResult:
    """Iterate ``method`` (see METHODS) with step ``alpha`` from world.q0 until the tip is within ``tol``.

    Every step is checked along the straight joint-space motion (conservative advancement): a
    step that would enter rho0 of a circle -- or pass through one -- stops the run as 'unsafe'.
    """
    if method not in METHODS:
        raise InputValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if not (alpha > 0 and np.isfinite(alpha)) or not max_iter >= 0 or not (tol > 0 and np.isfinite(tol)):
        raise InputValueError(f"run: need finite alpha > 0, max_iter >= 0 and tol > 0, got {alpha}, {max_iter}, {tol}")
    if not np.isfinite(beta):
        raise InputValueError(f"run: beta must be finite, got {beta}")
    p = (params or PotentialParams()).packed()
    rec = max_iter if record else 0
    Q = np.zeros((rec + 1, world.n))
    C = np.zeros(rec + 1)
    D = np.zeros((rec + 1, world.m))
    it, outcome, cmin, err = _RUN.entry(
        world.q0, world.packed, p, METHODS[method], float(alpha), float(beta), float(tol), int(max_iter), rec, Q, C, D
    )
    k = it + 1 if record else 0
    return RunResult(method, float(alpha), int(it), OUTCOMES[outcome], float(cmin), float(err), Q[:k], C[:k], D[:k])


def largest_safe_step(
    world: PlanarWorld,
    method: str,
    params: PotentialParams | None = None,
    alpha0: float = 1e-3,
    alpha_max: float = 1.0,
    tol: float = 0.02,
    max_iter: int = 1000,
    beta: float = 0.9,
    rel_tol: float = 0.02,
    max_runs: int = 40,
    tried: list | None = None,
) -> tuple[float, RunResult, int]:
    """Largest step (up to ``alpha_max``) whose run reaches the goal and never passes into or through an obstacle.

    Grows alpha by 2x from ``alpha0`` while the runs are safe (reached, or capped at ``max_iter``),
    then bisects between the last safe and the first unsafe step to ``rel_tol``. Of the steps
    tried it returns the largest whose run reached the goal: a safe step whose run never arrives
    (stuck in a local minimum, or circling one) is no step to choose. If no run reached, the
    largest safe one (capped). Returns (alpha, its run, number of runs made); alpha = 0 with the
    last run if even alpha0 is unsafe. ``tried``, if given, receives (alpha, run) of every run made.
    """
    tried = [] if tried is None else tried
    tried.clear()

    def safe(a: float) -> bool:
        res = run(world, method, a, params, tol, max_iter, beta)
        tried.append((a, res))
        return res.status not in ("unsafe", "non-finite")

    lo, hi, a = 0.0, None, alpha0
    while len(tried) < max_runs:
        if not safe(a):
            hi = a
            break
        lo = a
        if a >= alpha_max:
            break
        a = min(2.0 * a, alpha_max)
    while hi is not None and lo > 0.0 and len(tried) < max_runs and (hi - lo) > rel_tol * lo:
        mid = 0.5 * (lo + hi)
        if safe(mid):
            lo = mid
        else:
            hi = mid
    pool = [t for t in tried if t[1].status == "reached"] or [t for t in tried if t[1].status == "capped"]
    if not pool:
        return 0.0, tried[-1][1], len(tried)
    alpha, res = max(pool, key=lambda t: t[0])
    return alpha, res, len(tried)
