"""A real-time source's deadlines: one per period of the wall clock, the ticks the timer let pass
missed, and the overload of a window in which most are missed."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from airship_runtime.deadlines import OVERLOAD_MISSED_FRACTION, OVERLOAD_WINDOW_S, Deadlines

PERIOD_S = 0.002
WINDOW = round(OVERLOAD_WINDOW_S / PERIOD_S)


def started(at_s: float = 100.0) -> Deadlines:
    deadlines = Deadlines(PERIOD_S)
    deadlines.start(at_s)
    return deadlines


def test_ticks_on_time_miss_only_the_unanswered() -> None:
    deadlines = started()
    for period in range(1, 11):                  # a little late or early: the nearest period
        deadlines.tick(100.0 + (period + 0.3 * (-1) ** period) * PERIOD_S, answered=period != 4)
    assert (deadlines.count, deadlines.missed) == (10, 1)


def test_ticks_the_timer_let_pass_are_deadlines_missed() -> None:
    deadlines = started()
    deadlines.tick(100.0 + 1 * PERIOD_S, answered=True)
    deadlines.tick(100.0 + 5 * PERIOD_S, answered=True)     # periods 2, 3, 4 had no tick
    assert (deadlines.count, deadlines.missed) == (5, 3)
    deadlines.tick(100.0 + 9 * PERIOD_S, answered=False)    # 6, 7, 8 none; 9's step unanswered
    assert (deadlines.count, deadlines.missed) == (9, 7)


@settings(max_examples=60, deadline=None)
@given(gaps=st.lists(st.floats(0.1, 12.0), min_size=1, max_size=300),
       answered=st.lists(st.booleans(), min_size=300, max_size=300))
def test_deadlines_bound_the_missed_and_the_ticks(gaps: list[float], answered: list[bool]) -> None:
    """Ticks any number of periods apart (a second tick in a period takes the next): there are
    at least as many deadlines as ticks and as periods elapsed, and every period without a
    tick is missed."""
    deadlines, now_s = started(), 100.0
    for gap, was_answered in zip(gaps, answered):
        now_s += gap * PERIOD_S
        deadlines.tick(now_s, was_answered)
    ticks = len(gaps)
    assert deadlines.count >= ticks
    assert deadlines.count - ticks <= deadlines.missed <= deadlines.count
    assert deadlines.count >= round((now_s - 100.0) / PERIOD_S)


def test_a_window_mostly_missed_is_an_overload_and_half_is_not() -> None:
    half = started()
    for period in range(1, WINDOW + 1):
        half.tick(100.0 + period * PERIOD_S, answered=period % 2 == 0)
    assert half.missed == WINDOW * OVERLOAD_MISSED_FRACTION and half.overload() is None
    over = started()
    for period in range(1, WINDOW + 1):
        assert over.overload() is None                    # weighed once the window is full
        over.tick(100.0 + period * PERIOD_S, answered=period % 2 == 0 and period != 2)
    assert over.overload() == (f'missed {WINDOW // 2 + 1} of the last {WINDOW} deadlines '
                               f'(50 % in {OVERLOAD_WINDOW_S:g} s)')
    assert over.overload() is None                        # a new window has begun


def test_the_next_window_is_weighed_alone() -> None:
    deadlines = started()
    for period in range(1, WINDOW + 1):                   # all missed: an overload
        deadlines.tick(100.0 + period * PERIOD_S, answered=False)
    assert deadlines.overload() is not None
    for period in range(WINDOW + 1, 2 * WINDOW + 1):      # then none missed
        deadlines.tick(100.0 + period * PERIOD_S, answered=True)
    assert deadlines.overload() is None and deadlines.missed == WINDOW
