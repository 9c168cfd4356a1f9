"""Command latencies of a real-time source: percentiles in bounded memory and time; the time a
node's steps take.

A source paced by the wall clock records one latency per step (500 a second, for as long as a
telemetry session lasts) and reports percentiles on /diagnostics once a second from the thread
that must meet the next deadline. A list sorted at each report costs 2 ms after a minute and
grows without bound; this histogram costs the same after an hour. Pure: no rclpy.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

#: Bin width (s): the percentiles are exact to half of it.
RESOLUTION_S = 1e-6
#: Latencies up to this (s) are binned; longer ones, rare, are kept as they are.
BINNED_RANGE_S = 0.1


class LatencyHistogram:
    """Latencies (s of wall time) in RESOLUTION_S bins up to BINNED_RANGE_S, the rest kept."""

    def __init__(self) -> None:
        self._counts = np.zeros(round(BINNED_RANGE_S / RESOLUTION_S), dtype=np.int64)
        self._beyond: list[float] = []
        self.max_s = math.nan

    @property
    def count(self) -> int:
        """How many latencies were recorded."""
        return int(self._counts.sum()) + len(self._beyond)

    def add(self, latency_s: float) -> None:
        """Record one latency (s; from a monotonic clock, so never negative: a negative one
        counts as 0 rather than wrapping to the last bin)."""
        latency_s = max(latency_s, 0.0)
        index = int(latency_s / RESOLUTION_S)
        if index < len(self._counts):
            self._counts[index] += 1
        else:
            self._beyond.append(latency_s)
        if not latency_s <= self.max_s:            # also the first (max_s is NaN)
            self.max_s = latency_s

    def percentiles(self, *percents: float) -> tuple[float, ...]:
        """The nearest-rank percentiles (s): for each p in [0, 100], the smallest latency that at
        least p % of them do not exceed (a binned one as its bin's middle); NaN while empty."""
        cumulative = np.cumsum(self._counts)
        binned = int(cumulative[-1])
        beyond = sorted(self._beyond)
        count = binned + len(beyond)
        if count == 0:
            return tuple(math.nan for _ in percents)
        values = []
        for percent in percents:
            # 1-based; exact: 28 * 25 / 100.0 is 7.000000000000001 in floats, rank 8
            rank = max(1, math.ceil(Fraction(percent) * count / 100))
            if rank <= binned:
                index = int(np.searchsorted(cumulative, rank))
                values.append((index + 0.5) * RESOLUTION_S)
            else:
                values.append(beyond[rank - binned - 1])
        return tuple(values)


class ComputeTime:
    """Wall time (s) of one kind of a node's work (its steps, its preparations for the next)
    per /diagnostics period, reported as `<name>_mean_us` and `<name>_max_us`."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._reported: dict[str, str] = {}
        self.count, self.total_s, self.max_s = 0, 0.0, 0.0

    def reset(self) -> None:
        """End the period (its figures stay those reported until one with work ends)."""
        if self.count:
            self._reported = self.figures()
        self.count, self.total_s, self.max_s = 0, 0.0, 0.0

    def add(self, seconds: float) -> None:
        """Record one piece of work that took `seconds` (s)."""
        self.count += 1
        self.total_s += seconds
        self.max_s = max(self.max_s, seconds)

    def figures(self) -> dict[str, str]:
        """Mean and max of the period (µs, 1 decimal); of the last period with work while this
        one has none (a node waiting at the end of a run); {} before any."""
        if not self.count:
            return self._reported
        return {f'{self.name}_mean_us': f'{self.total_s / self.count * 1e6:.1f}',
                f'{self.name}_max_us': f'{self.max_s * 1e6:.1f}'}
