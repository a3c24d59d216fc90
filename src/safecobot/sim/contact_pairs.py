"""Explicit contact pairs for a compiled cell: the same contacts without MuJoCo's broad phase.

MuJoCo finds candidate contacts every step by sorting all geoms' bounding boxes and filtering
the pairs (contype/conaffinity, parent-child, excludes). The cell's pairs never change (robot
capsules against table, floor, obstacles and coworker), so listing them once as ``<pair>``
elements and switching the filter off gives identical contacts for ~1 µs less a step (about
10 % of the cell's physics).

The pairs are exactly those MuJoCo's filter admits (see "Collision detection" in MuJoCo's
documentation): geoms of different weld bodies, not parent and child (unless the parent is the
world), not excluded, with ``(contype_a & conaffinity_b) | (contype_b & conaffinity_a)``.
A pair's contact parameters are the geoms' mixed ones; the conversion only runs when all
colliding geoms share their parameters and have names, so mixing is the identity and the
result is the same model. Otherwise the model is returned unchanged.
"""

from __future__ import annotations

import numpy as np


def filtered_geom_pairs(mj) -> list[tuple[int, int]]:
    """Geom id pairs (i < j) that MuJoCo's broad-phase filter lets through, for ``mj`` (MjModel)."""
    weld, parent = mj.body_weldid, mj.body_parentid
    excluded = {int(s) for s in mj.exclude_signature}
    filter_parent = not (mj.opt.disableflags & _disable_bit("mjDSBL_FILTERPARENT"))
    pairs = []
    for i in range(mj.ngeom):
        for j in range(i + 1, mj.ngeom):
            if not ((mj.geom_contype[i] & mj.geom_conaffinity[j]) or (mj.geom_contype[j] & mj.geom_conaffinity[i])):
                continue
            wi, wj = int(weld[mj.geom_bodyid[i]]), int(weld[mj.geom_bodyid[j]])
            if wi == wj:
                continue
            if filter_parent and (
                (wi != 0 and int(weld[parent[wj]]) == wi) or (wj != 0 and int(weld[parent[wi]]) == wj)
            ):
                continue
            lo, hi = min(wi, wj), max(wi, wj)
            if (lo << 16) + hi in excluded:
                continue
            pairs.append((i, j))
    return pairs


def _disable_bit(name: str) -> int:
    import mujoco

    return int(getattr(mujoco.mjtDisableBit, name))


def _params(mj, g: int) -> tuple:
    """Geom ``g``'s contact parameters: condim, priority, margin, gap, friction (3), solref, solimp, solmix.

    ``solmix`` only where the MuJoCo version still has it (4.2 dropped ``geom_solmix``).
    """
    solmix = getattr(mj, "geom_solmix", None)
    return (
        int(mj.geom_condim[g]),
        int(mj.geom_priority[g]),
        float(mj.geom_margin[g]),
        float(mj.geom_gap[g]),
        *np.asarray(mj.geom_friction[g], float).tolist(),
        *np.asarray(mj.geom_solref[g], float).tolist(),
        *np.asarray(mj.geom_solimp[g], float).tolist(),
        *([] if solmix is None else [float(solmix[g])]),
    )


def with_explicit_pairs(xml: str, mj):
    """The model of ``xml`` (compiled as ``mj``) with its filtered contacts as explicit pairs.

    Returns a new ``MjModel`` whose geoms all have contype = conaffinity = 0 and one ``<pair>``
    per admissible geom pair, or ``mj`` itself when the conversion would not be exact (unnamed
    colliding geoms, differing contact parameters, or contacts disabled).
    """
    import mujoco

    if mj.opt.disableflags & _disable_bit("mjDSBL_CONTACT") or mj.npair or mj.nflex:
        return mj
    pairs = filtered_geom_pairs(mj)
    geoms = sorted({g for p in pairs for g in p})
    names = [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(mj.ngeom)]
    if not pairs or any(not names[g] for g in geoms) or len({_params(mj, g) for g in geoms}) != 1:
        return mj
    spec = mujoco.MjSpec.from_string(xml)
    for g in spec.geoms:
        g.contype = 0
        g.conaffinity = 0
    p0 = _params(mj, geoms[0])
    f = mj.geom_friction[geoms[0]]
    for i, j in pairs:
        pair = spec.add_pair(geomname1=names[i], geomname2=names[j])
        pair.condim = p0[0]
        pair.margin = p0[2]
        pair.gap = p0[3]
        pair.friction = [f[0], f[0], f[1], f[2], f[2]]  # MuJoCo's expansion of a geom's 3 friction values
        pair.solref = mj.geom_solref[geoms[0]].tolist()
        pair.solimp = mj.geom_solimp[geoms[0]].tolist()
    return spec.compile()
