"""Counter-based random numbers keyed by (seed, vehicle id, step, stream).

A draw is a pure function of its key, so a vehicle's random numbers do not depend on which
other vehicles exist, on their order, or on the backend that asks. This is what makes runs
reproducible bit for bit, lets a SUMO run match the reference engine exactly, and makes the
light-cone truncation of the open road exact.

The generator is SplitMix64 (Steele, Lea & Flood 2014) evaluated at a counter: the key
(seed, vehicle id) selects a 64-bit stream origin, and (step, stream) indexes into it.
"""

import hashlib

import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

# Streams. Equations (3) and (5) need r1 (switch or not) and r (the new time gap).
R1 = 0
R = 1
RUBBERNECK = 2  # Section 3.2: does the vehicle rubberneck this step?
INIT = 3  # the initial time gap, drawn once at step 0
N_STREAMS = 4

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53
_LOW52 = np.uint64((1 << 52) - 1)
_S52 = np.uint64(52)
_ONE = np.uint64(1)
_TWO52_BITS = np.uint64(0x4330000000000000)  # the bits of the double 2**52


@intrinsic
def _bits_as_float(typingctx, bits):
    """The double whose IEEE-754 bits are the uint64 `bits` (a reinterpretation)."""
    if bits != types.uint64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return types.float64(types.uint64), codegen


@numba.njit(cache=True, inline="always", error_model="numpy")
def _exact_float(k):
    """float(k) for an integer k < 2**53, exactly, in operations that vectorise without
    AVX-512 (which alone converts 64-bit integers to doubles in vector registers; with AVX2
    the engine's loop converted lane by lane, and ran at 0.85 of its speed now). The low 52
    bits go into the mantissa of 2**52, which gives the double 2**52 + low: that is k where
    bit 52 of k is set, and 2**52 comes off again where it is clear. Both are exact."""
    low = _bits_as_float((k & _LOW52) | _TWO52_BITS)
    top_clear = (k >> _S52) - _ONE  # all ones where bit 52 is clear, else 0
    return low - _bits_as_float(top_clear & _TWO52_BITS)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _mix(z):
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@numba.njit(cache=True, error_model="numpy")
def vehicle_key(seed, vid):
    """The 64-bit stream origin of one vehicle; cache it, it is all a draw needs."""
    s = _mix(np.uint64(seed) * _GOLDEN + _GOLDEN)
    return _mix(s ^ (np.uint64(vid) * _M2 + _GOLDEN))


@numba.njit(cache=True, inline="always", error_model="numpy")
def offset(step, stream):
    """The part of a draw's counter that all vehicles share: hoist it out of vehicle loops."""
    counter = np.uint64(step) * np.uint64(N_STREAMS) + np.uint64(stream) + np.uint64(1)
    return counter * _GOLDEN


@numba.njit(cache=True, inline="always", error_model="numpy")
def draw_at(key, off):
    """`draw` given `offset(step, stream)`."""
    # k * 2**-53 for the 53-bit k: exact, so the same double however k is converted.
    return _exact_float(_mix(key + off) >> _S11) * _TO_UNIT


@numba.njit(cache=True, inline="always", error_model="numpy")
def draw(key, step, stream):
    """Uniform in [0, 1) for (vehicle key, step, stream); 53 random bits."""
    return draw_at(key, offset(step, stream))


@numba.njit(cache=True, error_model="numpy")
def vehicle_keys(seed, vids):
    out = np.empty(vids.shape[0], dtype=np.uint64)
    for i in range(vids.shape[0]):
        out[i] = vehicle_key(seed, vids[i])
    return out


@numba.njit(cache=True, error_model="numpy")
def draws(keys, step, stream):
    """Vectorised `draw` over an array of vehicle keys."""
    out = np.empty(keys.shape[0])
    for i in range(keys.shape[0]):
        out[i] = draw(keys[i], step, stream)
    return out


def id_hash(name: str) -> np.uint64:
    """A stable 64-bit hash of a vehicle's name (SUMO's vehicle id): the vid of `vehicle_key`.

    BLAKE2b with an 8-byte digest, read little-endian: the same on every machine and Python
    version (unlike `hash`), so a SUMO run's random numbers depend only on its vehicle ids.
    """
    digest = hashlib.blake2b(name.encode("utf-8"), digest_size=8).digest()
    return np.uint64(int.from_bytes(digest, "little"))
