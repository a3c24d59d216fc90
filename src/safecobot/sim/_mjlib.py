"""MuJoCo's C functions callable from Numba kernels, so whole control cycles run without Python.

The ``mujoco`` package ships ``libmujoco.so``; its Python bindings already loaded it. Loading
the same file into LLVM's symbol table lets ``@njit`` code call ``mj_step`` and friends by name
(``types.ExternalFunction``). The symbol is resolved by name when a kernel is compiled or loaded
from Numba's cache, so ``cache=True`` works: no process-specific address is baked in.

``mjModel*`` and ``mjData*`` are passed as integers (``MjModel._address``, ``MjData._address``).
Arrays of the model and data (``data.ctrl``, ``data.mocap_pos`` ...) are numpy views of the
same memory, so a kernel that writes ``ctrl`` then calls ``mj_step`` drives the simulation
exactly as Python code doing the same would.
"""

from __future__ import annotations

import ctypes
import glob
import os
from typing import Any

import llvmlite.binding as llvm
import mujoco
from numba import types


def _library_path() -> str:
    here = os.path.dirname(mujoco.__file__)
    found = sorted(
        glob.glob(os.path.join(here, "libmujoco.so*"))
        + glob.glob(os.path.join(here, "libmujoco*.dylib"))
        + glob.glob(os.path.join(here, "mujoco.dll"))
    )
    if not found:  # a broken installation, not a bad argument: the import itself fails
        raise ImportError(f"libmujoco not found beside the mujoco package in {here}: the compiled twin loop needs it")
    return found[0]


LIBRARY = _library_path()
llvm.load_library_permanently(LIBRARY)
# The same file the bindings use; dlopen hands back the loaded image, so both share MuJoCo's globals.
if ctypes.CDLL(LIBRARY).mj_version() != mujoco.mj_version():
    raise ImportError(f"{LIBRARY} is not the MuJoCo the Python bindings loaded ({mujoco.__version__})")

_ptr = types.voidptr
_f64p = types.CPointer(types.float64)

# Typed Any: Numba's ExternalFunction declares the call of its typing template, not of the C function.

#: void mj_step(const mjModel* m, mjData* d)
mj_step: Any = types.ExternalFunction("mj_step", types.void(_ptr, _ptr))
#: void mj_forward(const mjModel* m, mjData* d)
mj_forward: Any = types.ExternalFunction("mj_forward", types.void(_ptr, _ptr))
#: mjtNum mju_rayGeom(const mjtNum pos[3], const mjtNum mat[9], const mjtNum size[3],
#:                    const mjtNum pnt[3], const mjtNum vec[3], int geomtype, mjtNum normal[3]);
#: the distance along ``vec`` (a unit vector gives metres) to the geom's surface, or -1 if missed.
mju_rayGeom: Any = types.ExternalFunction(
    "mju_rayGeom", types.float64(_f64p, _f64p, _f64p, _f64p, _f64p, types.int32, _f64p)
)
