"""pymunk's step of one space called from compiled code: the C functions its wrappers call
(sim/batch.py steps a batch's spaces in one compiled call; issue 23).

A world's physics is three calls from Python into pymunk's wrappers (sim/physics.py):
``batch.set_space_bodies`` (the commanded velocities), ``Space.step``, and
``batch.get_space_bodies`` (the positions), about 7 us a space in Python's calls alone.
:func:`step_space` makes the same C calls in the same order, with the same buffers, on
a row of :data:`HANDLES` (the space, its two ``pmBatchedData`` and the buffers' arrays;
``Physics.c_handles``): ``cpSpaceEachBody`` with pymunk's setter iterator (its float
array's count set to 0 before and restored after, as ``set_space_bodies`` does),
``cpSpaceStep``, then the count cleared (``Buffer.clear``) and ``cpSpaceEachBody`` with
pymunk's getter. So the space does bit for bit what it does under the wrappers.

What ``Space.step`` does in Python around ``cpSpaceStep`` is not done here: the check of
newly added bodies' mass and moment, the adds and removes that callbacks deferred, the
post-step callbacks, and the release of the shapes removed before the step. A world's
callbacks only record (sim/physics.py) and its bodies are Physics.add's (mass 1,
infinite moment), so none of these has anything to do; a removed shape is merely kept
until the world's next ``Space.step`` in Python, or its end. The collision callbacks are
cffi ``extern "Python"`` functions: called from here, they take the GIL themselves.

The C functions are reached by name: ``llvmlite.binding.add_symbol`` at import binds
each name to its address in this process's pymunk, so the compiled code (cached, as
every kernel) holds names, not addresses. Only sim/_kernels/batch.py calls this: a
plain run steps its space through pymunk's wrappers and never compiles it.
"""

from __future__ import annotations

from typing import Any

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import types
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib

from . import jit

__all__ = ["HANDLES", "batched_data", "handles", "step_space"]

#: A space's row of handles (uint64 addresses): the cpSpace, the setter's pmBatchedData
#: and its float array, the getter's pmBatchedData and its float and int arrays, and
#: pymunk's two iterator functions (run-time values: the cached code holds no address).
(H_SPACE, H_SET, H_SET_FLOATS, H_GET, H_GET_FLOATS, H_GET_INTS, H_SETTER,
 H_GETTER) = range(8)
HANDLES = 8


def address(cdata: Any) -> int:
    """The address of a cffi pointer (or function), as an int."""
    return int(ffi.cast("uintptr_t", cdata))


def batched_data(fields: int, buffer: Any) -> Any:
    """A pmBatchedData of ``fields`` (pymunk's ``BodyFields`` value) on a ``batch.Buffer``:
    what ``batch.get_space_bodies`` / ``set_space_bodies`` make for each call, made once
    (the caller keeps it alive as long as its :func:`handles` are used)."""
    data = ffi.new("pmBatchedData *")
    data.fields = fields
    data.floatArray, data.intArray = buffer._float_arr, buffer._int_arr
    return data


def handles(space: Any, setter: Any, write: Any, getter: Any, read: Any) -> np.ndarray:
    """The row of :data:`HANDLES` of a pymunk ``space``: ``setter`` and ``getter`` its
    pmBatchedData (``ffi.new``, kept alive by the caller) for the Buffers ``write`` and
    ``read``."""
    row = np.zeros(HANDLES, dtype=np.uint64)
    row[H_SPACE] = address(space._space)
    row[H_SET], row[H_SET_FLOATS] = address(setter), address(write._float_arr)
    row[H_GET], row[H_GET_FLOATS] = address(getter), address(read._float_arr)
    row[H_GET_INTS] = address(read._int_arr)
    row[H_SETTER] = address(ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched"))
    row[H_GETTER] = address(ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched"))
    return row


# the count is a struct's first field (pymunk's batch.h); a pymunk laid out otherwise
# must not be written through _count_at
if ffi.offsetof("pmFloatArray", "num") or ffi.offsetof("pmIntArray", "num"):
    raise ImportError("pymunk's pmFloatArray / pmIntArray do not start with their count")

_PREFIX = "circnav_phys_"
for _name in ("cpSpaceStep", "cpSpaceEachBody"):
    llvm.add_symbol(_PREFIX + _name, address(ffi.addressof(lib, _name)))

# (pointers passed as 64-bit integers: the same registers in the C calling convention)
_space_step: Any = types.ExternalFunction(_PREFIX + "cpSpaceStep",
                                     types.void(types.uint64, types.float64))
_each_body: Any = types.ExternalFunction(_PREFIX + "cpSpaceEachBody",
                                    types.void(types.uint64, types.uint64, types.uint64))


def _count_typing(typingctx: Any, addr: Any) -> Any:
    sig = types.CPointer(types.int32)(addr)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int32)))

    return sig, codegen


#: (compiled code) A pointer to the ``num`` field of the pmFloatArray / pmIntArray at an
#: address (its first int).
_count_at: Any = intrinsic(_count_typing)


@jit
def step_space(h: np.ndarray, dt: float) -> None:
    """One space's step as the world's Physics does it in ``record`` mode: drive (the
    velocities of the registered buffer), ``cpSpaceStep(dt)``, read the positions."""
    count = numba.carray(_count_at(h[H_SET_FLOATS]), 1)
    before = count[0]
    count[0] = 0  # set_space_bodies: iterate from the start of the array
    _each_body(h[H_SPACE], h[H_SETTER], h[H_SET])
    count[0] = before
    _space_step(h[H_SPACE], dt)
    numba.carray(_count_at(h[H_GET_FLOATS]), 1)[0] = 0  # Buffer.clear
    numba.carray(_count_at(h[H_GET_INTS]), 1)[0] = 0
    _each_body(h[H_SPACE], h[H_GETTER], h[H_GET])
