"""numpy's float64 ``arctan2`` and ``power``, callable from compiled code, bit for bit.

On a CPU with AVX-512, numpy evaluates these two with SVML's high-accuracy routines (its own
copy, which its core module exports); elsewhere with the C library. numba's ``math`` always
calls the C library, which differs from SVML in the last bit for a few inputs in a hundred.
The planners' compiled kernels must give numpy's numbers exactly (the suites' results were
computed by the numpy code they replace), so they call :func:`atan2_into` and
:func:`power_into`: SVML's routines, eight lanes at a time, where numpy uses them, the C
library where it does not.

Which one numpy uses is read from its dispatch table
(:func:`numpy.lib.introspect.opt_func_info`) and checked on a probe set at import:
:data:`SVML` is the flag the kernels are called with.

Also here, for the kernels: numpy's ``maximum``, ``minimum`` and ``clip`` of two floats (its
handling of ties and NaN), its ``argmin`` and :func:`row_sum`, numpy's pairwise summation of
a row.
"""

from __future__ import annotations

import ctypes
import glob
import math
import os
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: The SVML routines numpy calls for float64 ``arctan2`` and ``power`` (8 lanes).
_ATAN2, _POW = "__svml_atan28_ha", "__svml_pow8_ha"


def _exported(names: tuple[str, ...]) -> bool:
    """Whether numpy's core module exports ``names``; if so they are made known to the
    compiler's linker (by address)."""
    import llvmlite.binding as llb

    found = glob.glob(os.path.join(os.path.dirname(np.__file__), "_core", "_multiarray_umath*"))
    if not found:
        return False
    try:
        lib = ctypes.CDLL(found[0])
        addresses = [ctypes.cast(getattr(lib, n), ctypes.c_void_p).value for n in names]
    except (OSError, AttributeError):
        return False
    for name, addr in zip(names, addresses, strict=True):
        llb.add_symbol(name, addr)
    return True


def _numpy_dispatch_svml() -> bool:
    """Whether numpy runs its AVX-512 (SVML) loops for float64 ``arctan2`` and ``power``."""
    try:
        from numpy.lib.introspect import opt_func_info
    except ImportError:  # numpy < 2.0: no introspection; the probe decides
        return True
    for name in ("arctan2", "power"):
        info = opt_func_info(func_name=f"^{name}$", signature="float64").get(name, {})
        current = [v.get("current", "") for k, v in info.items() if k.startswith("dd")]
        if not any("AVX512" in c or "X86_V4" in c for c in current):
            return False
    return True


_HAVE_SVML = _exported((_ATAN2, _POW))


def _vector_call(name: str) -> Any:
    """An intrinsic ``f(out, a, b, i)``: ``out[:8] = name(a[i:i+8], b[i:i+8])`` (8 lanes,
    ``a`` and ``b`` read from ``i``; the caller pads them to a multiple of 8)."""

    @intrinsic
    def call(typingctx: Any, out: Any, a: Any, b: Any, i: Any) -> Any:
        sig = types.void(out, a, b, i)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            vt = ir.VectorType(ir.DoubleType(), 8)
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vt, [vt, vt]),
                                                name)  # fmt: skip
            arrs = [context.make_array(t)(context, builder, v)
                    for t, v in zip(signature.args[:3], args[:3], strict=True)]  # fmt: skip
            idx = args[3]
            pa = builder.gep(arrs[1].data, [idx])
            pb = builder.gep(arrs[2].data, [idx])
            va = builder.load(builder.bitcast(pa, vt.as_pointer()), align=8)
            vb = builder.load(builder.bitcast(pb, vt.as_pointer()), align=8)
            res = builder.call(fn, [va, vb])
            builder.store(res, builder.bitcast(arrs[0].data, vt.as_pointer()), align=8)
            return context.get_dummy_value()

        return sig, codegen

    return call


if _HAVE_SVML:
    _svml_atan2 = _vector_call(_ATAN2)
    _svml_pow = _vector_call(_POW)

    @njit(cache=True)
    def _lanes(out: FloatArray, a: FloatArray, b: FloatArray, n: int, which: int) -> None:
        buf_a = np.empty(n + 8)
        buf_b = np.ones(n + 8)
        buf_a[n:] = 1.0
        buf_a[:n] = a[:n]
        buf_b[:n] = b[:n]
        lane = np.empty(8)
        for i in range(0, n, 8):
            if which == 0:
                _svml_atan2(lane, buf_a, buf_b, i)
            else:
                _svml_pow(lane, buf_a, buf_b, i)
            for j in range(min(8, n - i)):
                out[i + j] = lane[j]
else:

    @njit(cache=True)
    def _lanes(out: FloatArray, a: FloatArray, b: FloatArray, n: int, which: int) -> None:
        raise RuntimeError("SVML is not available in this numpy")


@njit(cache=True)
def atan2_into(out: FloatArray, y: FloatArray, x: FloatArray, n: int, svml: bool) -> None:
    """``out[:n] = numpy.arctan2(y[:n], x[:n])`` (1-D, float64), bit for bit with numpy
    when ``svml`` is :data:`SVML`."""
    if svml:
        _lanes(out, y, x, n, 0)
    else:
        for i in range(n):
            out[i] = math.atan2(y[i], x[i])


@njit(cache=True)
def power_into(out: FloatArray, x: FloatArray, p: FloatArray, n: int, svml: bool) -> None:
    """``out[:n] = numpy.power(x[:n], p[:n])`` (1-D, float64), bit for bit with numpy when
    ``svml`` is :data:`SVML`."""
    if svml:
        _lanes(out, x, p, n, 1)
    else:
        for i in range(n):
            out[i] = x[i] ** p[i]


def _probe(svml: bool) -> bool:
    """Whether the kernels with ``svml`` reproduce numpy on a probe set (every quadrant,
    zeros, tiny and huge magnitudes; bases and exponents across their range)."""
    rng = np.random.default_rng(20261224)
    n = 4099
    y = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 8, n)
    x = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 8, n)
    y[:4], x[:4] = (0.0, -0.0, 1.0, -1.0), (0.0, 0.0, 0.0, -0.0)
    base = np.abs(y) + 1e-300
    expo = rng.uniform(-4, 4, n)
    expo[:5] = (2.0, 0.5, 1.0, -1.0, 3.0)
    got_a, got_p = np.empty(n), np.empty(n)
    atan2_into(got_a, y, x, n, svml)
    power_into(got_p, base, expo, n, svml)
    return bool(np.array_equal(got_a, np.arctan2(y, x))
                and np.array_equal(got_p, np.power(base, expo)))  # fmt: skip


def _choose() -> tuple[bool, bool]:
    want = _HAVE_SVML and _numpy_dispatch_svml()
    # SVML's routines need AVX-512: tried only where numpy's dispatch table runs them.
    order = (True, False) if want else (False,)
    for svml in order:
        if _probe(svml):
            return svml, True
    return want, False


#: Whether the kernels call SVML (numpy does, on this CPU); :data:`EXACT`: whether that
#: reproduces numpy on the probe set. If neither choice does (a numpy with other routines),
#: the dispatch table's choice, and the kernels' numbers are numpy's within an ulp or so.
SVML, EXACT = _choose()

# --- numpy's semantics for scalars, and its summation order ------------------------------


@njit(cache=True, inline="always")
def maximum(a: float, b: float) -> float:
    """``numpy.maximum`` of two floats (``a`` when they tie, NaN first)."""
    return a if (a >= b or a != a) else b


@njit(cache=True, inline="always")
def minimum(a: float, b: float) -> float:
    """``numpy.minimum`` of two floats (``a`` when they tie, NaN first)."""
    return a if (a <= b or a != a) else b


@njit(cache=True, inline="always")
def clip(x: float, lo: float, hi: float) -> float:
    """``np.clip`` of a finite float: numpy's ``max`` then ``min`` (``a > b ? a : b``, then
    ``a < b ? a : b``, so that the sign of a zero comes out as numpy's)."""
    m = x if x > lo else lo
    return m if m < hi else hi


@njit(cache=True)
def argmin(a: FloatArray) -> int:
    """``numpy.argmin`` of a 1-D array: the first NaN, else the first least value."""
    best = 0
    for i in range(a.shape[0]):
        if a[i] != a[i]:
            return i
        if a[i] < a[best]:
            best = i
    return best


@njit(cache=True)
def _block_sum(a: FloatArray, lo: int, n: int) -> float:
    """numpy's pairwise sum of ``a[lo:lo + n]``, ``n <= 128``: in order below 8, else in
    8 running sums combined as a tree, then the rest in order."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def row_sum(a: FloatArray, lo: int, n: int) -> float:
    """``numpy.sum`` of ``a[lo:lo + n]`` (contiguous): blocks of at most 128 summed
    pairwise, longer rows halved (at a multiple of 8) and their halves' sums added — numpy's
    recursion, on a stack (numba's cache cannot hold a recursive function)."""
    if n <= 128:
        return _block_sum(a, lo, n)
    s_lo = np.empty(64, dtype=np.int64)
    s_n = np.empty(64, dtype=np.int64)
    phase = np.zeros(64, dtype=np.int64)
    left = np.empty(64)
    s_lo[0], s_n[0], top, ret = lo, n, 1, 0.0
    while top > 0:
        f = top - 1
        if s_n[f] <= 128:
            ret = _block_sum(a, s_lo[f], s_n[f])
            top -= 1
            continue
        half = s_n[f] // 2
        half -= half % 8
        if phase[f] == 0:  # the left half first
            phase[f] = 1
            s_lo[top], s_n[top], phase[top] = s_lo[f], half, 0
            top += 1
        elif phase[f] == 1:  # the left half's sum is in ret: the right half
            left[f], phase[f] = ret, 2
            s_lo[top], s_n[top], phase[top] = s_lo[f] + half, s_n[f] - half, 0
            top += 1
        else:
            ret = left[f] + ret
            top -= 1
    return ret


__all__ = [
    "EXACT", "SVML", "argmin", "atan2_into", "clip", "maximum", "minimum", "power_into",
    "row_sum",
]  # fmt: skip
