"""IndexedRng gives the draws of numpy.random.default_rng([seed, index]) bit for bit, and its
compiled seed hash equals the pure-Python reference (integer arithmetic: exact)."""

from __future__ import annotations

import numpy as np
import pytest

from flexwing_ros.core.rig import _rng

SEEDS = [0, 1, 3, 12345, 2**32 - 1, 2**32 + 7, 2**70 + 5]
INDICES = [0, 1, 2, 255, 499, 2**31, 2**32 - 1, 2**32, 2**33 + 1]


@pytest.mark.parametrize("seed", SEEDS)
def test_seed_words_are_numpys_seed_sequence(seed: int) -> None:
    for index in INDICES:
        ref = [int(v) for v in np.random.SeedSequence([seed, index]).generate_state(4, np.uint64)]
        words = _rng.uint32_words(seed) + _rng.uint32_words(index)
        assert _rng.seed_words_numpy(words) == ref
        assert _rng.seed_words(words) == ref  # the compiled kernel (the reference without numba)
        st = np.random.PCG64(np.random.SeedSequence([seed, index])).state["state"]
        assert _rng.pcg64_state(ref) == (st["state"], st["inc"])


@pytest.mark.parametrize("seed", SEEDS)
def test_indexed_rng_draws_what_default_rng_draws(seed: int) -> None:
    rng = _rng.IndexedRng(seed)
    for index in [*INDICES, *range(3, 40)]:
        gen = rng(index)
        ref = np.random.default_rng([seed, index])
        # the draw sequence of the instruments: normals, then uniforms, from one generator
        assert np.array_equal(gen.standard_normal(5), ref.standard_normal(5))
        assert np.array_equal(gen.random(5), ref.random(5))


def test_the_reference_mode_is_default_rng() -> None:
    a = _rng.IndexedRng(4, numpy=True)(9).standard_normal(3)
    assert np.array_equal(a, np.random.default_rng([4, 9]).standard_normal(3))


def test_negative_values_are_refused() -> None:
    with pytest.raises(ValueError):
        _rng.uint32_words(-1)


def test_the_in_place_reseed_is_used_and_leaves_a_fresh_generator() -> None:
    """With numba, the state is written into the PCG64 in place (checked at construction) and a
    half-used 32-bit draw does not leak into the next sample."""
    rng = _rng.IndexedRng(5)
    if _rng._reseed_nb is not None:
        assert rng._pcg is not None  # the layout check passed on this platform
    for index in (0, 1, 77, 2**32 - 1, 2**32 + 3):
        rng(index).integers(0, 9, dtype=np.uint32)  # leaves a buffered 32-bit half
        gen = rng(index)
        ref = np.random.default_rng([5, index])
        assert gen.bit_generator.state == ref.bit_generator.state
        assert gen.integers(0, 2**31, dtype=np.uint32) == ref.integers(0, 2**31, dtype=np.uint32)


def test_the_128_bit_kernel_equals_python_integers() -> None:
    if _rng._reseed_nb is None:
        pytest.skip("no numba: the kernel does not exist")
    words, pcg, buf = np.empty(4, np.uint64), np.empty(4, np.uint64), np.ones(2, np.uint32)
    for seed, index in [(0, 0), (2**64 - 1, 2**32 - 1), (123456789, 42)]:
        ent = np.array(_rng.uint32_words(seed) + _rng.uint32_words(index), dtype=np.uint64)
        _rng._reseed_nb(ent, words, pcg, buf)
        state, inc = _rng.pcg64_state(_rng.seed_words_numpy([int(v) for v in ent]))
        assert [int(v) for v in pcg] == [state & (2**64 - 1), state >> 64, inc & (2**64 - 1), inc >> 64]
        assert list(buf) == [0, 0]


def test_the_compiled_draws_are_default_rngs_bit_for_bit() -> None:
    """seeded_draws (PCG64, next_double and numpy's ziggurat in a kernel) draws what
    default_rng([seed, index]).standard_normal / .random draw: exact, integer arithmetic and
    the same tables; the long stream reaches the ziggurat's wedges and its tail beyond r."""
    tables = _rng.ziggurat_tables()
    if _rng.seeded_draws is None or tables is None:
        pytest.skip("no numba: the instruments draw through numpy")
    words, pcg = np.empty(4, np.uint64), np.empty(4, np.uint64)
    for seed in SEEDS:
        for index in [*INDICES[:7], *range(3, 60)]:
            ent = np.array(_rng.uint32_words(seed) + _rng.uint32_words(index), dtype=np.uint64)
            normals, uniforms = np.empty(7), np.empty(5)
            _rng.seeded_draws(ent, words, pcg, *tables, normals, uniforms)
            ref = np.random.default_rng([seed, index])
            assert np.array_equal(normals, ref.standard_normal(7))
            assert np.array_equal(uniforms, ref.random(5))
    ent = np.array(_rng.uint32_words(9) + [1], dtype=np.uint64)
    normals, uniforms = np.empty(400_000), np.empty(3)
    _rng.seeded_draws(ent, words, pcg, *tables, normals, uniforms)
    assert (np.abs(normals) > tables[3]).sum() > 20  # the tail was drawn
    ref = np.random.default_rng([9, 1])
    assert np.array_equal(normals, ref.standard_normal(normals.size))
    assert np.array_equal(uniforms, ref.random(3))
