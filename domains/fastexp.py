"""A vectorisable ``exp`` for the ``fast`` kernel precision, and the tanh and sigmoid built on it; and
:func:`exp_elementwise`, the exact ``exp`` of a numpy array that numpy code calls instead of ``np.exp``.

numba's PyPI build has no SVML, so ``math.exp`` in a jitted loop is a scalar call into the C library and
keeps a loop over hidden units from vectorising. :func:`exp_fast` is written in plain arithmetic that LLVM
inlines and vectorises: Cody-Waite range reduction ``x = k ln2 + r`` with ``|r| <= ln2 / 2`` (``k`` found by
the round-to-nearest trick of adding 1.5 * 2**52), the degree-13 Taylor polynomial of ``exp(r)`` by Horner
(its truncation error, ``r**14 / 14!``, is below 5e-18 relative), and the scale ``2**k`` built from its bits.

Accuracy (tests/test_fast_kernel.py checks it): within 2 ulp of ``np.exp`` on [-708, 709]; the argument is
clamped to that range, so below -708 it returns ``exp(-708)`` (about 3e-308) instead of a subnormal or 0.
:func:`tanh_fast` and :func:`sigmoid_fast` are within 1e-15 absolute of ``np.tanh`` and the logistic
function. None of it is bit-identical to the library's ``exp``: it is used only under ``kernel.precision:
fast`` (the exact kernels of docs/design.md#kernel-contract keep ``math.exp``).

Every function runs in plain Python too (``.py_func``), with the same IEEE operations in the same order, so
the jitted and pure-Python results agree bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic, overload

__all__ = ["EXP_MIN", "EXP_MAX", "bits_to_float", "exp_fast", "tanh_fast", "sigmoid_fast", "tanh_into",
           "sigmoid_into", "exp_elementwise"]

#: The argument range of :func:`exp_fast`; arguments outside are clamped to it.
EXP_MIN = -708.0
EXP_MAX = 709.0

_LOG2E = 1.4426950408889634
# ln 2 split so that k * _LN2_HI is exact for |k| < 2**11 (fdlibm's constants)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_ROUND = 6755399441055744.0  # 1.5 * 2**52: x + _ROUND - _ROUND rounds x to the nearest integer (|x| < 2**51)
_EXPONENT_BIAS = 1023

# 1 / n! for n = 13 .. 2, Horner order (the last two steps, 1 + r * (1 + ...), are written out)
_C13 = 1.0 / 6227020800.0
_C12 = 1.0 / 479001600.0
_C11 = 1.0 / 39916800.0
_C10 = 1.0 / 3628800.0
_C9 = 1.0 / 362880.0
_C8 = 1.0 / 40320.0
_C7 = 1.0 / 5040.0
_C6 = 1.0 / 720.0
_C5 = 1.0 / 120.0
_C4 = 1.0 / 24.0
_C3 = 1.0 / 6.0
_C2 = 0.5


def bits_to_float(bits: int) -> float:
    """The float64 whose IEEE-754 bit pattern is the int64 ``bits`` (a reinterpretation, not a conversion)."""
    return float(np.int64(bits).view(np.float64))


@intrinsic
def _bitcast_int64_to_float64(typingctx, bits):
    if bits != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@overload(bits_to_float, inline="always")
def _bits_to_float_jit(bits):
    def impl(bits):
        return _bitcast_int64_to_float64(np.int64(bits))

    return impl


@njit(cache=True, inline="always", error_model="numpy")
def exp_fast(x: float) -> float:
    """``exp(x)`` to within 2 ulp for x in [EXP_MIN, EXP_MAX] (clamped there), branch-free (see the module)."""
    x = min(max(x, EXP_MIN), EXP_MAX)
    k = (x * _LOG2E + _ROUND) - _ROUND
    r = (x - k * _LN2_HI) - k * _LN2_LO
    p = _C13
    p = p * r + _C12
    p = p * r + _C11
    p = p * r + _C10
    p = p * r + _C9
    p = p * r + _C8
    p = p * r + _C7
    p = p * r + _C6
    p = p * r + _C5
    p = p * r + _C4
    p = p * r + _C3
    p = p * r + _C2
    p = p * r + 1.0
    p = p * r + 1.0
    return p * bits_to_float((int(k) + _EXPONENT_BIAS) << 52)


@njit(cache=True, inline="always", error_model="numpy")
def tanh_fast(x: float) -> float:
    """``tanh(x)`` through :func:`exp_fast`, as the exact kernel's ``_tanh`` through ``math.exp``: the
    argument clamped to [-20, 20] (tanh(20) rounds to 1.0), then ``(e - 1) / (e + 1)`` with ``e = exp(2x)``."""
    e = exp_fast(2.0 * min(max(x, -20.0), 20.0))
    return (e - 1.0) / (e + 1.0)


@njit(cache=True, inline="always", error_model="numpy")
def sigmoid_fast(x: float) -> float:
    """The logistic function through :func:`exp_fast`, branch-free: ``e = exp(-|x|)``, then ``1 / (1 + e)``
    for x >= 0 and ``e / (1 + e)`` below (neither loses precision to cancellation)."""
    e = exp_fast(-abs(x))
    s = 1.0 / (1.0 + e)
    return s if x >= 0.0 else e * s


@njit(cache=True, error_model="numpy")
def tanh_into(values, lo, hi):
    """``values[lo:hi] = tanh_fast(values[lo:hi])`` in place: one loop LLVM vectorises."""
    for i in range(lo, hi):
        values[i] = tanh_fast(values[i])


@njit(cache=True, error_model="numpy")
def sigmoid_into(values, lo, hi):
    """``values[lo:hi] = sigmoid_fast(values[lo:hi])`` in place: one loop LLVM vectorises."""
    for i in range(lo, hi):
        values[i] = sigmoid_fast(values[i])


@njit(cache=True)
def _exp_into(x, out):
    for i in range(x.shape[0]):
        out[i] = math.exp(x[i])


def exp_elementwise(x: np.ndarray) -> np.ndarray:
    """``exp`` of every element (float64, any shape) through the C library's scalar ``exp``: the same bits on
    every CPU, where ``np.exp`` on an array picks AVX-512 kernels at run time that round differently."""
    a = np.asarray(x, dtype=np.float64)
    out = np.empty(a.shape)
    _exp_into(np.ravel(a), out.reshape(-1))  # ravel copies only a non-contiguous array; 0-d stays 0-d
    return out
