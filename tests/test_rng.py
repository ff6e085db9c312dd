"""The counter-based generator: a draw is a pure function of its key."""

import numpy as np
from scipy import stats

from sumo_iidm import rng


def test_draw_depends_only_on_its_key():
    keys = rng.vehicle_keys(np.uint64(7), np.arange(100, dtype=np.int64))
    shuffled_ids = np.random.default_rng(0).permutation(100).astype(np.int64)
    shuffled = rng.vehicle_keys(np.uint64(7), shuffled_ids)
    # The same vehicle gets the same numbers whatever the order or the company.
    a = rng.draws(keys, 12345, rng.R1)
    b = rng.draws(shuffled, 12345, rng.R1)
    assert np.array_equal(a[shuffled_ids], b)
    alone = rng.vehicle_keys(np.uint64(7), np.array([42], dtype=np.int64))
    assert rng.draws(alone, 12345, rng.R1)[0] == a[42]


def test_seed_step_and_stream_each_change_the_draw():
    k1 = np.uint64(rng.vehicle_key(1, 5))
    k2 = np.uint64(rng.vehicle_key(2, 5))
    base = rng.draw(k1, 10, rng.R1)
    assert rng.draw(k2, 10, rng.R1) != base
    assert rng.draw(k1, 11, rng.R1) != base
    assert rng.draw(k1, 10, rng.R) != base


def test_draws_are_uniform_and_uncorrelated():
    keys = rng.vehicle_keys(np.uint64(3), np.arange(200, dtype=np.int64))
    samples = np.concatenate([rng.draws(keys, s, rng.R1) for s in range(500)])
    assert samples.min() >= 0.0 and samples.max() < 1.0
    assert stats.kstest(samples, "uniform").pvalue > 1e-3
    # Consecutive steps of one vehicle and neighbouring vehicles are independent.
    series = np.array([rng.draw(keys[0], s, rng.R1) for s in range(20000)])
    assert abs(np.corrcoef(series[:-1], series[1:])[0, 1]) < 0.03
    a = rng.draws(keys, 0, rng.R1)
    b = rng.draws(keys, 0, rng.R)
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.25


MASK64 = (1 << 64) - 1


def _splitmix64_draw(key: int, step: int, stream: int) -> float:
    """The documented draw in Python integers: SplitMix64's output function at the counter
    key + (4 step + stream + 1) * golden, its top 53 bits scaled to [0, 1)."""
    z = (key + (step * rng.N_STREAMS + stream + 1) * 0x9E3779B97F4A7C15) & MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    z ^= z >> 31
    return (z >> 11) / 2.0**53  # exact: a 53-bit integer times a power of two


def test_a_draw_is_splitmix64_at_its_counter_to_the_last_bit():
    # The compiled draw converts its 53 bits without a 64-bit integer conversion (which
    # does not vectorise without AVX-512); the value must be the exact one all the same.
    keys = rng.vehicle_keys(np.uint64(11), np.arange(300, dtype=np.int64))
    for step in (0, 1, 7, 123_456, 2**40):
        for stream in (rng.R1, rng.R, rng.RUBBERNECK):
            got = rng.draws(keys, step, stream)
            want = [_splitmix64_draw(int(k), step, stream) for k in keys]
            assert got.tolist() == want


def test_every_53_bit_integer_converts_to_its_own_double_exactly():
    # Both halves of the conversion: bit 52 set (2**52 stays on) and clear (it comes off).
    edges = [0, 1, 2, 2**52 - 1, 2**52, 2**52 + 1, 2**53 - 2, 2**53 - 1]
    rand = np.random.default_rng(4).integers(0, 2**53, size=2000, dtype=np.uint64).tolist()
    for k in edges + rand:
        assert rng._exact_float(np.uint64(k)) == float(k)
