"""The real-time source's latency histogram against the nearest-rank percentiles of the
sorted samples; a node's compute time per /diagnostics period."""

from __future__ import annotations

import math
from fractions import Fraction

from hypothesis import given, settings
from hypothesis import strategies as st

from airship_runtime.latency import BINNED_RANGE_S, RESOLUTION_S, ComputeTime, LatencyHistogram

#: Latencies (s): mostly binned, some beyond the binned range (kept as they are).
latencies = st.lists(st.one_of(st.floats(0.0, BINNED_RANGE_S * 0.999),
                               st.floats(BINNED_RANGE_S, 5.0)), min_size=1, max_size=400)


@settings(max_examples=80, deadline=None)
@given(samples=latencies, percent=st.integers(0, 100))
def test_percentiles_are_the_nearest_rank_ones_to_half_a_bin(samples: list[float],
                                                               percent: int) -> None:
    histogram = LatencyHistogram()
    for sample in samples:
        histogram.add(sample)
    # numpy's inverted_cdf to the rank, which it takes from floats: n * p / 100 exact here
    # (numpy's 25 * 0.28 = 7.000000000000001 takes the 8th of 25 for 28 %)
    expected = sorted(samples)[max(1, math.ceil(Fraction(percent) * len(samples) / 100)) - 1]
    (got,) = histogram.percentiles(percent)
    tolerance = RESOLUTION_S / 2 if expected < BINNED_RANGE_S else 0.0
    assert abs(got - expected) <= tolerance * (1 + 1e-9)
    assert histogram.max_s == max(samples)
    assert histogram.count == len(samples)


def test_a_percentile_that_falls_on_a_whole_rank_takes_that_rank() -> None:
    """28 % of 25 latencies is the 7th: 0 here, not the 8th that 28 * 25 / 100.0 rounds to."""
    histogram = LatencyHistogram()
    for latency_s in [0.0] * 7 + [0.0625] * 18:
        histogram.add(latency_s)
    assert histogram.percentiles(28) == (RESOLUTION_S / 2,)


def test_an_empty_histogram_reports_nan() -> None:
    histogram = LatencyHistogram()
    assert all(math.isnan(value) for value in (*histogram.percentiles(50, 99), histogram.max_s))


def test_a_negative_latency_counts_as_zero_not_as_the_longest() -> None:
    histogram = LatencyHistogram()
    for latency_s in (-1e-3, 2e-3, 3e-3):
        histogram.add(latency_s)
    lowest, highest = histogram.percentiles(0, 100)
    assert lowest == RESOLUTION_S / 2
    assert abs(highest - 3e-3) <= RESOLUTION_S


@given(st.lists(st.lists(st.floats(0.0, 0.01), max_size=20), min_size=1, max_size=5))
def test_compute_time_reports_each_period_and_keeps_the_last_with_work(periods: list[list[float]]
                                                                      ) -> None:
    times, reported = ComputeTime('step_time'), {}
    for period in periods:
        for seconds in period:
            times.add(seconds)
        if period:
            reported = {'step_time_mean_us': f'{sum(period) / len(period) * 1e6:.1f}',
                        'step_time_max_us': f'{max(period) * 1e6:.1f}'}
        assert times.figures() == reported          # an idle period repeats the last figures
        times.reset()
