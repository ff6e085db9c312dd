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
