"""Sensor and motor noise drawn by compiled code: a component's generator as a state array.

``Draws(generator)`` holds the generator's PCG64 state (``stream_of``: a ``uint64[4]``) and fills arrays
with its next normals (``normal``), uniforms (``uniform``) or doubles in [0, 1) (``unit``), compiled and
without the GIL: a noisy kernel's ``Kernel.draws`` is one of them, so the numpy-facing method and the
compiled blocks (which draw a block ahead on a second thread) take the same numbers from the same
state. The generator itself does not advance; the state array does.

The numbers are those of ``numpy.random.Generator`` on the same state (the generators of
``framework.seeding`` are PCG64), at about half the cost: PCG64 is O'Neill's 128-bit LCG with the XSL-RR
output; the normal is numpy's ziggurat (256 layers, numba's copy of numpy's tables,
``numba.np.random._constants``); the uniform is ``low + (high - low) * (next >> 11) / 2^53``. A test
compares long streams with numpy's, so a result stays what it was when numpy drew it.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic
from numba.np.random._constants import fi_double, ki_double, wi_double, ziggurat_nor_inv_r, ziggurat_nor_r

MULTIPLIER_HI = np.uint64(0x2360ED051FC65DA4)  # PCG64's 128-bit multiplier, high and low words
MULTIPLIER_LO = np.uint64(0x4385DF649FCCF645)
WORD = (1 << 64) - 1
KI, WI, FI = np.asarray(ki_double, np.uint64), np.asarray(wi_double, np.float64), np.asarray(fi_double, np.float64)
NOR_R, NOR_INV_R = float(ziggurat_nor_r), float(ziggurat_nor_inv_r)


def stream_of(generator: np.random.Generator) -> np.ndarray:
    """``uint64[4]`` (state high, state low, increment high, increment low) of a PCG64 ``generator``; the
    kernels' draws from it are the generator's next draws (the generator itself does not advance)."""
    state = generator.bit_generator.state
    if state["bit_generator"] != "PCG64":
        raise TypeError(f"kernel noise needs a PCG64 generator, got {state['bit_generator']}")
    s, inc = state["state"]["state"], state["state"]["inc"]
    return np.array([s >> 64, s & WORD, inc >> 64, inc & WORD], dtype=np.uint64)


@intrinsic
def _mul_hi(typingctx, a, b):
    """The high 64 bits of the 128-bit product of two uint64 (LLVM's i128 multiply)."""

    def codegen(context, builder, signature, args):
        wide = ir.IntType(128)
        product = builder.mul(builder.zext(args[0], wide), builder.zext(args[1], wide))
        return builder.trunc(builder.lshr(product, ir.Constant(wide, 64)), ir.IntType(64))

    return types.uint64(types.uint64, types.uint64), codegen


@njit(cache=True, inline="always")
def _next(hi, lo, inc_hi, inc_lo):
    """PCG64's step: ``(state high, state low, output)``, the state times the multiplier plus the
    increment (mod 2^128), the output its XSL-RR. The state travels in registers, not in the array."""
    low = lo * MULTIPLIER_LO
    high = _mul_hi(lo, MULTIPLIER_LO) + lo * MULTIPLIER_HI + hi * MULTIPLIER_LO
    lo = low + inc_lo
    hi = high + inc_hi + np.uint64(lo < low)
    word = hi ^ lo
    turn = hi >> np.uint64(58)
    return hi, lo, (word >> turn) | (word << ((np.uint64(64) - turn) & np.uint64(63)))


@njit(cache=True, inline="always")
def _unit(word):
    """numpy's double in [0, 1) of an output: its top 53 bits over 2^53."""
    return np.float64(word >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always")
def _layer(word):
    """One ziggurat try of an output: ``(layer, |mantissa|, x)`` (numpy's bit layout)."""
    idx = np.intp(word & np.uint64(0xFF))
    r = word >> np.uint64(8)
    rabs = (r >> np.uint64(1)) & np.uint64(0x000FFFFFFFFFFFFF)
    # times +-1 (exact): a branch on the sign would miss half the time (measured: 8 against 3.7 ns)
    x = np.float64(np.int64(rabs)) * WI[idx] * (1.0 - 2.0 * np.float64(np.int64(r & np.uint64(1))))
    return idx, rabs, x


@njit(cache=True)
def _normal_rare(hi, lo, inc_hi, inc_lo, idx, rabs, x):
    """The ziggurat after a try outside its layer's box (about 0.7 % of draws): the base layer's tail,
    or the wedge test, and new tries until one is accepted; ``(state high, state low, value)``."""
    while True:
        if idx == 0:
            while True:
                hi, lo, word = _next(hi, lo, inc_hi, inc_lo)
                xx = -NOR_INV_R * np.log1p(-_unit(word))
                hi, lo, word = _next(hi, lo, inc_hi, inc_lo)
                yy = -np.log1p(-_unit(word))
                if yy + yy > xx * xx:
                    return hi, lo, (-(NOR_R + xx) if (rabs >> np.uint64(8)) & np.uint64(1) else NOR_R + xx)
        hi, lo, word = _next(hi, lo, inc_hi, inc_lo)
        if (FI[idx - 1] - FI[idx]) * _unit(word) + FI[idx] < np.exp(-0.5 * x * x):
            return hi, lo, x
        hi, lo, word = _next(hi, lo, inc_hi, inc_lo)
        idx, rabs, x = _layer(word)
        if rabs < KI[idx]:
            return hi, lo, x


@njit(cache=True, nogil=True)
def fill_normal(stream, out):
    """``out`` filled with the stream's next standard normals (numpy's ziggurat ``standard_normal``)."""
    hi, lo, inc_hi, inc_lo = stream[0], stream[1], stream[2], stream[3]
    for i in range(out.shape[0]):
        hi, lo, word = _next(hi, lo, inc_hi, inc_lo)
        idx, rabs, x = _layer(word)
        if rabs >= KI[idx]:
            hi, lo, x = _normal_rare(hi, lo, inc_hi, inc_lo, idx, rabs, x)
        out[i] = x
    stream[0], stream[1] = hi, lo


@njit(cache=True, nogil=True)
def fill_uniform(stream, low, high, out):
    """``out`` filled with the stream's next uniforms in [low, high): ``low + (high - low) * random()``."""
    hi, lo, inc_hi, inc_lo = stream[0], stream[1], stream[2], stream[3]
    for i in range(out.shape[0]):
        hi, lo, word = _next(hi, lo, inc_hi, inc_lo)
        out[i] = low + (high - low) * _unit(word)
    stream[0], stream[1] = hi, lo


class Draws:
    """A component's random numbers, from ``generator``'s stream (its next draws), in arrays."""

    def __init__(self, generator: np.random.Generator):
        self.stream = stream_of(generator)

    def normal(self, shape: tuple[int, ...]) -> np.ndarray:
        """Standard normals: ``generator.standard_normal(shape)``."""
        out = np.empty(shape)
        fill_normal(self.stream, out.reshape(-1))
        return out

    def uniform(self, low: float, high: float, shape: tuple[int, ...]) -> np.ndarray:
        """``generator.uniform(low, high, shape)``."""
        out = np.empty(shape)
        fill_uniform(self.stream, float(low), float(high), out.reshape(-1))
        return out

    def unit(self, shape: tuple[int, ...]) -> np.ndarray:
        """``generator.random(shape)``."""
        return self.uniform(0.0, 1.0, shape)
