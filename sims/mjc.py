"""MuJoCo's ``mj_step1``/``mj_step2`` callable from numba, so whole step loops run compiled.

The Python bindings ship ``libmujoco``; loading the same file with ctypes returns the library
the bindings already use (same process, same global state). The functions' addresses and the
raw ``mjModel*``/``mjData*`` pointers (``MjModel._address``) are passed to compiled code as
integers and called through :func:`call_model_data`, a numba intrinsic, so the compiled loop
stays cacheable (no address is baked into it).
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import mujoco
from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def call_model_data(typingctx, function, model, data):  # noqa: ARG001 (numba signature)
    """Call the C function at address ``function`` as ``void f(const mjModel*, mjData*)``."""
    signature = types.void(types.uint64, types.uint64, types.uint64)

    def codegen(context, builder, sig, args):  # noqa: ARG001
        word = ir.IntType(64)
        pointer = builder.inttoptr(
            args[0], ir.FunctionType(ir.VoidType(), [word, word]).as_pointer()
        )
        builder.call(pointer, [args[1], args[2]])
        return context.get_dummy_value()

    return signature, codegen


@functools.cache
def _library() -> ctypes.CDLL | None:
    folder = Path(mujoco.__file__).parent
    candidates = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    for path in candidates:
        try:
            return ctypes.CDLL(str(path))
        except OSError:
            continue
    return None


def function_address(name: str) -> int | None:
    """Address of MuJoCo's C function ``name`` (e.g. ``"mj_step"``), or None where the library
    or the function is not found."""
    library = _library()
    if library is None:
        return None
    address = ctypes.cast(getattr(library, name, None), ctypes.c_void_p).value
    return int(address) if address else None


@functools.cache
def step_addresses() -> tuple[int, int] | None:
    """Addresses of ``mj_step1`` and ``mj_step2``, or None where the library is not found
    (the simulation then steps from Python, slower but identical)."""
    step1, step2 = function_address("mj_step1"), function_address("mj_step2")
    return None if step1 is None or step2 is None else (step1, step2)
