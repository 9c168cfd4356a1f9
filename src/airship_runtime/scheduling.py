"""The scheduler of a node process: the real-time priority the runner asks for (no rclpy here:
the runner reads the variable's name without starting ROS)."""

from __future__ import annotations

import os

from airship_runtime.step import ConfigError

#: The environment variable by which the runner asks a node process for the real-time
#: scheduler: SCHED_FIFO at this priority (1-99); unset or 0, the default scheduler.
RT_PRIORITY_ENV = 'AIRSHIP_SIL_RT_PRIORITY'


def request_rt_priority() -> str | None:
    """Put this process under SCHED_FIFO at the priority RT_PRIORITY_ENV asks for, before
    rclpy starts the middleware's threads, which inherit it. The woken node then runs at once
    instead of waiting for its turn on a busy core. Returns why it was refused (for the log),
    else None; ConfigError for a value that is not a priority."""
    text = os.environ.get(RT_PRIORITY_ENV, '0')
    priority = int(text) if text.isascii() and text.isdigit() else -1
    if not 0 <= priority <= 99:
        raise ConfigError(f'{RT_PRIORITY_ENV}={text!r}: allowed: 0 (the default scheduler) to 99')
    if priority == 0:
        return None
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return (f'real-time priority {priority} refused ({exc.strerror}: it needs CAP_SYS_NICE or '
                'an rtprio limit, see `ulimit -r`); the default scheduler')
    return None


def scheduling() -> str:
    """This process's scheduler, for diagnostics: 'SCHED_FIFO <priority>' or 'SCHED_OTHER'."""
    if os.sched_getscheduler(0) == os.SCHED_FIFO:
        return f'SCHED_FIFO {os.sched_getparam(0).sched_priority}'
    return 'SCHED_OTHER'
