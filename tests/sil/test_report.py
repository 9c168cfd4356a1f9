"""The report's figures draw a long time series through its buckets' extremes."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from airship_sil.report import PLOT_BUCKETS, _envelope


@settings(max_examples=60, deadline=None)
@given(steps=st.integers(1, 12 * PLOT_BUCKETS), seed=st.integers(0, 2**32 - 1),
       kind=st.sampled_from(('noise', 'walk', 'steps')))
def test_the_envelope_keeps_the_ends_and_every_buckets_lowest_and_highest_in_time_order(
        steps: int, seed: int, kind: str) -> None:
    rng = np.random.default_rng(seed)
    values = {'noise': lambda: rng.normal(size=steps),
              'walk': lambda: np.cumsum(rng.normal(size=steps)),
              'steps': lambda: np.repeat(rng.integers(-2, 3, size=steps // 50 + 1), 50)[:steps]
              .astype(float)}[kind]()
    t = np.arange(steps) * 0.002
    kept_t, kept = _envelope(t, values)
    index = np.rint(kept_t / 0.002).astype(int)
    assert np.all(np.diff(index) > 0)                           # samples of the series, in order
    np.testing.assert_array_equal(kept, values[index])
    assert index[0] == 0 and index[-1] == len(values) - 1
    size = -(-steps // PLOT_BUCKETS)
    assert len(kept) <= 2 * PLOT_BUCKETS + size + 2
    for start in range(0, steps, size):
        bucket = values[start:start + size]
        inside = kept[(index >= start) & (index < start + size)]
        assert inside.min() == bucket.min() and inside.max() == bucket.max()
