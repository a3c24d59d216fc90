"""Calling Numba kernels from Python without the dispatcher's per-call type resolution.

A Numba dispatcher spends ~0.15 µs per array argument working out which compiled overload to
run, and Python-side shape checks cost as much again. The public wrappers therefore pass every
argument in one fixed layout (model arrays C-contiguous, joint vectors as any-stride float64
1-D arrays whose lengths the kernels check themselves, outputs C-contiguous), compile that one
signature on first use, and then jump straight to its entry point. Only the memory layout
matters to the entry point (dtype, ndim, contiguity); the read-only flag is a typing detail and
kernels never write to their inputs.
"""

from __future__ import annotations

from numba import types

#: Argument types of the kernel signatures.
PACKED = types.Array(types.float64, 2, "C", readonly=True)  # RobotModel.packed, tcp_offset
CONST_VEC = types.Array(types.float64, 1, "C", readonly=True)  # RobotModel.gravity
VEC = types.Array(types.float64, 1, "A")  # joint vectors and points: any stride
OUT1 = types.Array(types.float64, 1, "C")
OUT2 = types.Array(types.float64, 2, "C")
OUT3 = types.Array(types.float64, 3, "C")
INT = types.int64


class FastKernel:
    """A ``@njit`` kernel called through the entry point of one explicit signature.

    Callers must pass arguments whose layout matches ``signature``; the public wrappers
    guarantee it (float64 ndarrays of the right ndim; outputs allocated or checked C-contiguous).

    With ``slot=(namespace, name)`` the first call also replaces ``namespace[name]`` (a module's
    ``globals()`` or a dict of kernels) by the bare entry point, so later calls skip this object's
    own Python-level ``__call__`` as well (about 0.27 µs per call on the benchmark machine).
    """

    __slots__ = ("_entry", "_slot", "dispatcher", "signature")

    def __init__(self, dispatcher, *signature, slot: tuple[dict, str] | None = None) -> None:
        self.dispatcher = dispatcher
        self.signature = tuple(signature)
        self._entry = None
        self._slot = slot

    @property
    def entry(self):
        """The compiled entry point (compiled, or loaded from Numba's cache, on first use)."""
        if self._entry is None:
            self.dispatcher.compile(self.signature)
            self._entry = self.dispatcher.overloads[self.signature].entry_point
            if self._slot is not None:
                namespace, name = self._slot
                namespace[name] = self._entry
        return self._entry

    def __call__(self, *args):
        return self.entry(*args)
