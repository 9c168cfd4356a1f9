"""The deadlines of a source paced by the wall clock, and when it is overloaded. Pure: no rclpy.

Each period of the wall clock since the clock started is a deadline: the step of the tick
before must be answered (its command in) by the tick. rcl moves a late timer to its next period
rather than firing the ticks it let pass, so a tick finds its period by the clock (the nearest
on the timer's grid); the periods passed without a tick are deadlines missed, each of them.

A source at real-time priority (SCHED_FIFO) whose loop cannot keep up takes the cores from all
that runs below it, for good where the kernel does not throttle real-time threads
(`/proc/sys/kernel/sched_rt_runtime_us` -1 or equal to the period): the recorder falls behind
and is killed before it closes its bag, and the runner, starved, sees no progress. So such a
loop is stopped as overloaded once it misses most of the deadlines of a whole window.
"""

from __future__ import annotations

#: The window (s of wall time) over which the missed deadlines are weighed.
OVERLOAD_WINDOW_S = 5.0
#: A window in which more than this fraction of the deadlines is missed is an overload.
OVERLOAD_MISSED_FRACTION = 0.5


class Deadlines:
    """The deadlines of a source's ticks (period `period_s`; times in s of a monotonic clock)."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._started_s = 0.0
        #: Deadlines so far: the latest period on the timer's grid.
        self.count = 0
        #: Of them, missed: passed without a tick, or ticked with the step before unanswered.
        self.missed = 0
        self._window_periods = round(OVERLOAD_WINDOW_S / period_s)
        self._window_start = (0, 0)          # (count, missed) when the window began

    def start(self, now_s: float) -> None:
        """The clock starts at `now_s`: the first deadline is a period later."""
        self._started_s = now_s

    def tick(self, now_s: float, answered: bool) -> None:
        """A tick of the timer at `now_s`; `answered`: whether the step before has its command."""
        period = round((now_s - self._started_s) / self.period_s)
        self.missed += max(0, period - self.count - 1)
        self.count = max(period, self.count + 1)
        if not answered:
            self.missed += 1

    def overload(self) -> str | None:
        """Once a window is full: why it is an overload (one line), or None; then a new window."""
        count, missed = self._window_start
        if self.count - count < self._window_periods:
            return None
        self._window_start = (self.count, self.missed)
        window_missed, window = self.missed - missed, self.count - count
        if window_missed <= OVERLOAD_MISSED_FRACTION * window:
            return None
        return (f'missed {window_missed} of the last {window} deadlines '
                f'({100 * window_missed / window:.0f} % in {window * self.period_s:g} s)')
