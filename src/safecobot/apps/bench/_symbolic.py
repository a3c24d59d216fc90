"""Symbolic-Lagrangian Christoffel symbols generated with sympy: the baseline of thesis Table 5.2.

The reference (``a01_generateChristoffelSymbolicFunction.m``) builds the mass matrix
``M = sum_l m_l Jv_l^T Jv_l + Jw_l^T I_l Jw_l`` symbolically in q, differentiates it (eq. 5.36)
and lets MATLAB's code generator optimise the result; for 5 DoF that took about a week. The
same construction here:

1. M(q) from the modified DH transforms with numeric constants and ``sympy.cos/sin(q_i)``
   (``Jv_l[:, j] = k_j x (p_cl - p_j)``, ``Jw_l[:, j] = R_l^T k_j``, j <= l);
2. common-subexpression elimination of M's unique entries (``sympy.cse``);
3. exact symbolic differentiation of the cse'd expressions by the chain rule, each intermediate
   ``x_m = e_m(q, x_0..x_{m-1})`` getting derivative symbols
   ``dx_m/dq_k = de_m/dq_k + sum_j de_m/dx_j dx_j/dq_k`` (forward mode; zero terms are dropped);
4. the unique Christoffel entries ``c_ij^k = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)``,
   i <= j (75 for 5 DoF, as the reference), turned into one Python function by
   ``sympy.lambdify`` whose common subexpressions are the ones from steps 2-3.

Differentiating the cse'd expressions instead of the expanded M is what keeps generation at
seconds: ``sympy.diff`` on the full expression trees takes minutes already at 4 DoF. The
generated function is the same mathematics (each derivative is exact), only shared.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ...robots import RobotModel


@dataclass(frozen=True)
class SymbolicChristoffel:
    """A generated Christoffel function and what it cost to make.

    Attributes
    ----------
    n : int
        Number of joints.
    function : callable
        ``function(q) -> list`` of the unique entries ``c_ij^k`` (k outer, then i <= j).
    source : str
        The generated Python source.
    generation_s : float
        Wall time of steps 1-4 [s].
    index : tuple of ndarray
        (k, i, j) of each returned entry.
    """

    n: int
    function: Callable[[np.ndarray], list]
    source: str
    generation_s: float
    index: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.n
        kij = np.array([(k, i, j) for k in range(n) for i in range(n) for j in range(i, n)]).T
        object.__setattr__(self, "index", tuple(np.ascontiguousarray(a) for a in kij))

    def __call__(self, q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """G[k, i, j] = c_ij^k at q, unpacked into a full (n, n, n) array as the reference does."""
        k, i, j = self.index
        G = np.empty((self.n,) * 3) if out is None else out
        vals = self.function(q)
        G[k, i, j] = vals
        G[k, j, i] = vals
        return G


def compile_with_numba(sym: SymbolicChristoffel) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """The generated function and its unpacking into G, both compiled with Numba: ``f(q, G) -> G``.

    Compiling the unpacking too matters: boxing the 75 Python floats of the list and scattering
    them with NumPy would cost more than the compiled arithmetic. Compilation of the 5-DoF source
    takes about a minute; the first call triggers it.
    """
    import numba

    entries = numba.njit(sym.function)
    K, I, J = sym.index

    @numba.njit
    def fill(q, G):
        vals = entries(q)
        for r in range(len(vals)):
            G[K[r], I[r], J[r]] = vals[r]
            G[K[r], J[r], I[r]] = vals[r]
        return G

    return fill


def symbolic_mass_matrix(m: RobotModel):
    """M(q) of ``m`` as a sympy Matrix in the symbols q1..qn (numeric constants elsewhere).

    Returns
    -------
    q : tuple of sympy.Symbol
    M : sympy.Matrix, shape (n, n)
    """
    import sympy as sp

    n = m.n
    q = sp.symbols(f"q1:{n + 1}")
    R, p = sp.eye(3), sp.zeros(3, 1)
    frames = []
    for i in range(n):
        ca, sa = float(np.cos(m.alpha[i])), float(np.sin(m.alpha[i]))
        cq, sq = sp.cos(q[i]), sp.sin(q[i])
        # A_i = RotX(alpha) TransX(a) RotZ(q) TransZ(d)
        p = p + R[:, 0] * float(m.a[i])
        R = R * sp.Matrix([[1, 0, 0], [0, ca, -sa], [0, sa, ca]]) * sp.Matrix([[cq, -sq, 0], [sq, cq, 0], [0, 0, 1]])
        p = p + R[:, 2] * float(m.d[i])
        frames.append((R, p))
    M = sp.zeros(n, n)
    for link, (R_l, p_l) in enumerate(frames):
        pc = p_l + R_l * sp.Matrix(m.com[link].tolist())
        Jv, Jw = sp.zeros(3, n), sp.zeros(3, n)
        for j in range(link + 1):
            R_j, p_j = frames[j]
            Jv[:, j] = R_j[:, 2].cross(pc - p_j)
            Jw[:, j] = R_l.T * R_j[:, 2]  # joint j's axis in link frame l, where I_l is given
        M += float(m.mass[link]) * (Jv.T * Jv) + Jw.T * sp.Matrix(m.inertia[link].tolist()) * Jw
    return q, M


def _chain_rule(replacements, outputs, q):
    """Forward-mode symbolic derivatives over a cse'd expression list.

    Parameters
    ----------
    replacements : list of (Symbol, Expr)
        ``sympy.cse`` replacements, in evaluation order.
    outputs : list of Expr
        Reduced expressions (in q and the replacement symbols).
    q : tuple of Symbol

    Returns
    -------
    definitions : list of (Symbol, Expr)
        The replacements interleaved with the derivative symbols they need, in evaluation order.
    derivatives : list of list of Expr
        ``derivatives[k][r]`` = d outputs[r] / d q_k.
    """
    import sympy as sp

    d_of: dict = {}  # (symbol, k) -> derivative symbol; absent means identically zero

    def total(expr, k):
        d = sp.diff(expr, q[k])
        for y in expr.free_symbols:
            dy = d_of.get((y, k))
            if dy is not None:
                d += sp.diff(expr, y) * dy
        return d

    definitions = []
    for x, e in replacements:
        definitions.append((x, e))
        for k in range(len(q)):
            d = total(e, k)
            if d != 0:
                dx = sp.Symbol(f"d{x.name}_{k}")
                definitions.append((dx, d))
                d_of[(x, k)] = dx
    derivatives = [[total(o, k) for o in outputs] for k in range(len(q))]
    return definitions, derivatives


def _needed(definitions, outputs):
    """The definitions that the outputs depend on (dead-code elimination), in order."""
    want = set().union(*(o.free_symbols for o in outputs))
    keep = []
    for x, e in reversed(definitions):
        if x in want:
            keep.append((x, e))
            want |= e.free_symbols
    return keep[::-1]


def generate_christoffel(m: RobotModel) -> SymbolicChristoffel:
    """Generate the symbolic-Lagrangian Christoffel function of ``m`` (see the module docstring).

    Generation grows steeply with n (the expressions do): a few seconds at 3 DoF, about a minute
    at 5 DoF on a laptop core; beyond 6 DoF expect a long wait.
    """
    import sympy as sp

    t0 = time.perf_counter()
    n = m.n
    q, M = symbolic_mass_matrix(m)
    pairs = [(i, j) for i in range(n) for j in range(i, n)]
    slot = {}
    for r, (i, j) in enumerate(pairs):
        slot[(i, j)] = slot[(j, i)] = r
    replacements, reduced = sp.cse([M[i, j] for i, j in pairs], symbols=sp.numbered_symbols("x"))
    definitions, dM = _chain_rule(replacements, reduced, q)

    def dm(a, i, j):  # d M_ij / d q_a
        return dM[a][slot[(i, j)]]

    entries = [(dm(i, k, j) + dm(j, k, i) - dm(k, i, j)) / 2 for k in range(n) for i in range(n) for j in range(i, n)]
    definitions = _needed(definitions, entries)
    function = sp.lambdify([q], entries, modules="math", cse=lambda exprs: (definitions, exprs), docstring_limit=0)
    source = inspect.getsource(function)
    return SymbolicChristoffel(n, function, source, time.perf_counter() - t0)
