"""``numpy.random.default_rng([seed, index])`` without its set-up cost, same draws.

The instruments draw their noise from ``default_rng([seed, index])`` per sample, so a sample is
reproducible whatever the call history. Building that generator costs ~40 us (a SeedSequence, a
PCG64, a Generator), more than the rest of an instrument's step. :class:`IndexedRng` keeps one
PCG64 and one Generator for the whole run and, per sample, computes the PCG64 state that
``SeedSequence([seed, index])`` seeds (numpy's documented hash mixing, compiled) and loads it:
the generator is then in exactly the state a fresh ``default_rng([seed, index])`` starts in, so
every draw is bit-identical (test/rig/test_rng.py holds it against numpy for many seeds and
indices).

Inside a kernel, :func:`seeded_draws` gives the same draws with no Generator at all: the PCG64
step, numpy's next_double and its 256-layer ziggurat for the normals, on a local copy of the
state (what one instrument sample needs, in one compiled call).
"""

from __future__ import annotations

import numpy as np

from flexwing_ros.core import _backend

# numpy.random.SeedSequence's hash constants (numpy/random/bit_generator.pyx, "a hash from
# Melissa O'Neill's seed_seq_fe"); pool of 4 words.
_POOL = 4
_INIT_A = 0x43B0D7E5
_MULT_A = 0x931E8875
_INIT_B = 0x8B51F9DD
_MULT_B = 0x58F38DED
_MIX_L = 0xCA01F9DD
_MIX_R = 0x4973F715
_M32 = 0xFFFFFFFF
# PCG64's 128-bit LCG multiplier (pcg64.h, PCG_DEFAULT_MULTIPLIER_128).
_PCG_MULT = (2549297995355413924 << 64) | 4865540595714422341
_M128 = (1 << 128) - 1


def uint32_words(n: int) -> list[int]:
    """The 32-bit words SeedSequence makes of a non-negative int (least significant first; 0 -> [0])."""
    if n < 0:
        raise ValueError("seeds and indices must be non-negative")
    words = [] if n else [0]
    while n:
        words.append(n & _M32)
        n >>= 32
    return words


def seed_words_numpy(entropy: list[int]) -> list[int]:
    """The four 64-bit words ``SeedSequence(entropy).generate_state(4, uint64)`` returns
    (reference of the compiled kernel; entropy as 32-bit words)."""
    hc = _INIT_A

    def hashmix(value: int) -> int:
        nonlocal hc
        value = (value ^ hc) & _M32
        hc = (hc * _MULT_A) & _M32
        value = (value * hc) & _M32
        return value ^ (value >> 16)

    def mix(x: int, y: int) -> int:
        r = (_MIX_L * x - _MIX_R * y) & _M32
        return r ^ (r >> 16)

    pool = [hashmix(entropy[i] if i < len(entropy) else 0) for i in range(_POOL)]
    for src in range(_POOL):
        for dst in range(_POOL):
            if src != dst:
                pool[dst] = mix(pool[dst], hashmix(pool[src]))
    for src in range(_POOL, len(entropy)):
        for dst in range(_POOL):
            pool[dst] = mix(pool[dst], hashmix(entropy[src]))
    hb = _INIT_B
    out32 = []
    for i in range(8):
        v = (pool[i % _POOL] ^ hb) & _M32
        hb = (hb * _MULT_B) & _M32
        v = (v * hb) & _M32
        out32.append(v ^ (v >> 16))
    return [out32[2 * k] | (out32[2 * k + 1] << 32) for k in range(4)]


if _backend.HAVE_NUMBA:

    @_backend.njit(cache=True, nogil=True)
    def _seed_words_nb(entropy, out):  # type: ignore[no-untyped-def]
        # uint64 holding 32-bit values, masked after every product: numba's uint32 arithmetic
        # would promote mixed operands to int64/float64.
        m32 = np.uint64(0xFFFFFFFF)
        s16 = np.uint64(16)
        hc = np.uint64(0x43B0D7E5)
        mult_a = np.uint64(0x931E8875)
        pool = np.zeros(4, dtype=np.uint64)
        n = entropy.shape[0]
        for i in range(4):
            v = entropy[i] if i < n else np.uint64(0)
            v = (v ^ hc) & m32
            hc = (hc * mult_a) & m32
            v = (v * hc) & m32
            pool[i] = v ^ (v >> s16)
        ml = np.uint64(0xCA01F9DD)
        mr = np.uint64(0x4973F715)
        for src in range(4 + max(0, n - 4)):
            for dst in range(4):
                if src < 4 and src == dst:
                    continue
                v = pool[src] if src < 4 else entropy[src]
                v = (v ^ hc) & m32
                hc = (hc * mult_a) & m32
                v = (v * hc) & m32
                v = v ^ (v >> s16)
                r = ((ml * pool[dst]) - (mr * v)) & m32
                pool[dst] = r ^ (r >> s16)
        hb = np.uint64(0x8B51F9DD)
        mult_b = np.uint64(0x58F38DED)
        for k in range(4):
            lo_hi = np.zeros(2, dtype=np.uint64)
            for j in range(2):
                v = (pool[(2 * k + j) % 4] ^ hb) & m32
                hb = (hb * mult_b) & m32
                v = (v * hb) & m32
                lo_hi[j] = v ^ (v >> s16)
            out[k] = lo_hi[0] | (lo_hi[1] << np.uint64(32))

    @_backend.njit(cache=True, nogil=True)
    def _mul64(a, b):  # type: ignore[no-untyped-def]
        # full 64 x 64 -> 128-bit product as (high, low), from 32-bit halves
        m32 = np.uint64(0xFFFFFFFF)
        s32 = np.uint64(32)
        a0, a1, b0, b1 = a & m32, a >> s32, b & m32, b >> s32
        p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
        mid = (p00 >> s32) + (p01 & m32) + (p10 & m32)
        return p11 + (p01 >> s32) + (p10 >> s32) + (mid >> s32), (p00 & m32) | (mid << s32)

    @_backend.njit(cache=True, nogil=True)
    def _reseed_nb(entropy, words, pcg, buffered):  # type: ignore[no-untyped-def]
        # pcg <- the PCG64 state words [state low, state high, inc low, inc high] that
        # pcg64_state(seed_words(entropy)) gives (128-bit arithmetic on 64-bit halves); no
        # buffered 32-bit half (has_uint32, uinteger = 0), as a fresh generator
        buffered[0] = 0
        buffered[1] = 0
        _seed_words_nb(entropy, words)
        one = np.uint64(1)
        s63 = np.uint64(63)
        mul_hi, mul_lo = np.uint64(2549297995355413924), np.uint64(4865540595714422341)
        inc_hi = (words[2] << one) | (words[3] >> s63)
        inc_lo = (words[3] << one) | one
        lo = inc_lo + words[1]  # state = inc + initstate
        hi = inc_hi + words[0] + (one if lo < inc_lo else np.uint64(0))
        phi, plo = _mul64(lo, mul_lo)  # state * mult + inc
        phi = phi + lo * mul_hi + hi * mul_lo
        lo2 = plo + inc_lo
        hi2 = phi + inc_hi + (one if lo2 < plo else np.uint64(0))
        pcg[0], pcg[1], pcg[2], pcg[3] = lo2, hi2, inc_lo, inc_hi

    @_backend.njit(cache=True, nogil=True)
    def pcg64_next64(pcg):  # type: ignore[no-untyped-def]
        # numpy's PCG64 (pcg64.h): one step of the 128-bit LCG, state = state * mult + inc, then
        # the XSL-RR output of the new state; pcg = [state low, state high, inc low, inc high]
        mul_hi, mul_lo = np.uint64(2549297995355413924), np.uint64(4865540595714422341)
        one = np.uint64(1)
        lo, hi = pcg[0], pcg[1]
        phi, plo = _mul64(lo, mul_lo)
        phi = phi + lo * mul_hi + hi * mul_lo
        lo2 = plo + pcg[2]
        hi2 = phi + pcg[3] + (one if lo2 < plo else np.uint64(0))
        pcg[0], pcg[1] = lo2, hi2
        value = hi2 ^ lo2
        rot = hi2 >> np.uint64(58)
        return (value >> rot) | (value << ((np.uint64(64) - rot) & np.uint64(63)))

    @_backend.njit(cache=True, nogil=True)
    def pcg64_double(pcg):  # type: ignore[no-untyped-def]
        # numpy's next_double: the top 53 bits of next64 over 2^53 (Generator.random)
        return np.float64(pcg64_next64(pcg) >> np.uint64(11)) * (1.0 / 9007199254740992.0)

    @_backend.njit(cache=True, nogil=True)
    def pcg64_normal(pcg, ki, wi, fi, r, inv_r):  # type: ignore[no-untyped-def]
        # numpy's random_standard_normal (distributions.c, the 256-layer ziggurat of
        # Generator.standard_normal): the same draws from the same PCG64 state, the same tables
        m8, m52 = np.uint64(0xFF), np.uint64(0x000FFFFFFFFFFFFF)
        one = np.uint64(1)
        while True:
            bits = pcg64_next64(pcg)
            idx = np.intp(bits & m8)
            bits = bits >> np.uint64(8)
            rabs = (bits >> one) & m52
            x = np.float64(rabs) * wi[idx]
            if bits & one:
                x = -x
            if rabs < ki[idx]:
                return x  # 99.3 % of the draws
            if idx == 0:  # the tail beyond r
                while True:
                    xx = -inv_r * np.log1p(-pcg64_double(pcg))
                    yy = -np.log1p(-pcg64_double(pcg))
                    if yy + yy > xx * xx:
                        return -(r + xx) if (rabs >> np.uint64(8)) & one else r + xx
            elif (fi[idx - 1] - fi[idx]) * pcg64_double(pcg) + fi[idx] < np.exp(-0.5 * x * x):
                return x

    @_backend.njit(cache=True, nogil=True)
    def reseed_into(entropy, words, pcg):  # type: ignore[no-untyped-def]
        """pcg <- the PCG64 state of ``default_rng(entropy)`` (a local copy, not numpy's)."""
        buffered = np.empty(2, dtype=np.uint32)
        _reseed_nb(entropy, words, pcg, buffered)

    @_backend.njit(cache=True, nogil=True)
    def seeded_draws(entropy, words, pcg, ki, wi, fi, r, inv_r, normals, uniforms):  # type: ignore[no-untyped-def]
        """``g = default_rng(entropy); normals[:] = g.standard_normal(n); uniforms[:] = g.random(m)``,
        bit for bit, inside a kernel (words, pcg: (4,) uint64 scratch)."""
        reseed_into(entropy, words, pcg)
        for i in range(normals.shape[0]):
            normals[i] = pcg64_normal(pcg, ki, wi, fi, r, inv_r)
        for i in range(uniforms.shape[0]):
            uniforms[i] = pcg64_double(pcg)

    def seed_words(entropy: list[int]) -> list[int]:
        """Compiled :func:`seed_words_numpy`."""
        out = np.empty(4, dtype=np.uint64)
        _seed_words_nb(np.asarray(entropy, dtype=np.uint64), out)
        return out.tolist()  # type: ignore[no-any-return]
else:  # pragma: no cover - the reference is the kernel
    _seed_words_nb = None
    _reseed_nb = None
    pcg64_next64 = pcg64_double = pcg64_normal = reseed_into = seeded_draws = None
    seed_words = seed_words_numpy


def ziggurat_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float] | None:
    """(ki, wi, fi, r, 1/r) of numpy's standard-normal ziggurat, as numba ships them for its own
    Generator support (the same tables as numpy's), or None where they cannot be had: the
    callers then draw through numpy. :func:`pcg64_normal` takes them as arguments."""
    if not _backend.HAVE_NUMBA:
        return None
    try:
        from numba.np.random import _constants as c  # noqa: PLC0415 - numba is the backend's

        tables = (np.ascontiguousarray(c.ki_double, dtype=np.uint64), np.ascontiguousarray(c.wi_double, dtype=np.float64),
                  np.ascontiguousarray(c.fi_double, dtype=np.float64), float(c.ziggurat_nor_r),
                  float(c.ziggurat_nor_inv_r))
    except Exception:  # noqa: BLE001 - a numba without them: numpy draws
        return None
    if tables[0].shape != (256,) or tables[1].shape != (256,) or tables[2].shape != (256,):
        return None
    return tables


def pcg64_state(words: list[int]) -> tuple[int, int]:
    """(state, inc) of PCG64 seeded with ``generate_state(4, uint64)`` words (pcg64_set_seed)."""
    initstate = (words[0] << 64) | words[1]
    inc = (((words[2] << 64) | words[3]) << 1 | 1) & _M128
    state = inc  # state 0, one step: 0 * mult + inc
    state = (state + initstate) & _M128
    state = (state * _PCG_MULT + inc) & _M128
    return state, inc


class _Memory:
    """An array interface onto memory numpy owns (the bit generator's state)."""

    def __init__(self, address: int, typestr: str, n: int) -> None:
        self.__array_interface__ = {"data": (address, False), "shape": (n,), "typestr": typestr, "version": 3}


def _view(address: int, typestr: str, n: int) -> np.ndarray:
    return np.asarray(_Memory(address, typestr, n))


class IndexedRng:
    """``rng(index)`` is a Generator in the state of ``numpy.random.default_rng([seed, index])``.

    The Generator returned is the same object every call (reseeded): draw from it before the next
    call. ``numpy=True`` returns a fresh ``default_rng([seed, index])`` instead (the reference).
    """

    def __init__(self, seed: int, numpy: bool = False) -> None:
        self.seed = int(seed)
        self.numpy = numpy
        self._seed_words = uint32_words(self.seed)
        self._bitgen = np.random.PCG64(0)
        self._gen = np.random.Generator(self._bitgen)
        self._inner: dict[str, int] = {"state": 0, "inc": 0}
        self._state = {"bit_generator": "PCG64", "state": self._inner, "has_uint32": 0, "uinteger": 0}
        self._entropy = np.array(self._seed_words + [0], dtype=np.uint64)
        self._out = np.empty(4, dtype=np.uint64)
        self._pcg = self._state_words() if (_reseed_nb is not None and not numpy) else None

    def _state_words(self) -> np.ndarray | None:
        """A uint64 view of the PCG64's own state (state, inc as low/high words), when its memory
        layout is the one this build of numpy uses on little-endian 64-bit platforms (checked: a
        state written there must give default_rng's draws), else None (the public setter is used)."""
        if np.dtype(np.intp).itemsize != 8 or np.little_endian is not True:
            return None  # the layout read below is that of little-endian 64-bit builds
        try:
            # pcg64_state (numpy/random/src/pcg64/pcg64.h): {pcg64_random_t *pcg_state; int
            # has_uint32; uint32_t uinteger}; pcg64_random_t: {state, inc} as 128-bit integers
            base = int(self._bitgen.ctypes.state_address)
            ptr = int(_view(base, "<u8", 1)[0])
            words = _view(ptr, "<u8", 4)
            self._buffered = _view(base + 8, "<u4", 2)
            self._gen.integers(0, 10, dtype=np.uint32)  # leaves a buffered half: the check covers its reset
            _reseed_nb(np.array(self._seed_words + [7], dtype=np.uint64), self._out, words, self._buffered)
            ref = np.random.default_rng([self.seed, 7])
            ok = (self._bitgen.state == ref.bit_generator.state
                  and np.array_equal(self._gen.standard_normal(4), ref.standard_normal(4))
                  and self._gen.integers(0, 2**31, dtype=np.uint32) == ref.integers(0, 2**31, dtype=np.uint32))
        except Exception:  # noqa: BLE001 - any failure: the public path
            return None
        return words if ok else None

    def __call__(self, index: int) -> np.random.Generator:
        if self.numpy:
            return np.random.default_rng([self.seed, index])
        if self._pcg is not None and 0 <= index <= _M32:
            # the usual case: the state written in place by one kernel
            self._entropy[-1] = index
            _reseed_nb(self._entropy, self._out, self._pcg, self._buffered)
            return self._gen
        if _seed_words_nb is not None and 0 <= index <= _M32:
            ent, out = self._entropy, self._out
            ent[-1] = index
            _seed_words_nb(ent, out)
            words = out.tolist()
        else:
            words = seed_words(self._seed_words + uint32_words(int(index)))
        state, inc = pcg64_state(words)
        inner = self._inner
        inner["state"] = state
        inner["inc"] = inc
        self._bitgen.state = self._state
        return self._gen


__all__ = ["IndexedRng", "pcg64_state", "seed_words", "seed_words_numpy", "seeded_draws", "uint32_words", "ziggurat_tables"]
