"""The real-time priority a node process asks for: granted, refused with the reason, or a bad
value refused as a configuration error; the middleware's threads that keep it and the one that
must not."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable

import pytest

from airship_runtime.scheduling import RT_PRIORITY_ENV, request_rt_priority, scheduling
from airship_runtime.step import ConfigError
from airship_sil.graph import graph_environment

#: A child process asks for priority 7, then reports its scheduler and that of a thread it
#: starts afterwards (the middleware's threads are started so).
CHILD = f'''
import os, threading
os.environ[{RT_PRIORITY_ENV!r}] = '7'
from airship_runtime.scheduling import request_rt_priority, scheduling
refused = request_rt_priority()
seen = []
thread = threading.Thread(target=lambda: seen.append(os.sched_getscheduler(0) == os.SCHED_FIFO))
thread.start(); thread.join()
print(refused or '', scheduling(), seen[0], sep='|')
'''


def test_a_granted_priority_holds_for_the_process_and_the_threads_it_starts_later() -> None:
    refused, policy, thread_fifo = subprocess.run(
        [sys.executable, '-c', CHILD], capture_output=True, text=True, timeout=60,
        check=True).stdout.strip().split('|')
    if refused:
        pytest.skip(f'this machine grants no real-time priority: {refused}')
    assert (policy, thread_fifo) == ('SCHED_FIFO 7', 'True')


#: A node process in the runner's environment at priority 7, as far as its middleware's threads:
#: each thread's name and scheduling policy.
MIDDLEWARE = '''
import os, rclpy
from airship_runtime.scheduling import request_rt_priority
print(request_rt_priority() or '')
rclpy.init()
node = rclpy.create_node('scheduling_probe')
for tid in os.listdir('/proc/self/task'):
    with open(f'/proc/self/task/{tid}/comm') as comm:
        print(comm.read().strip(), os.sched_getscheduler(int(tid)), sep='|')
'''


def test_the_middlewares_sender_thread_alone_is_kept_off_the_real_time_scheduler(
        domain_ids: Callable[[], int]) -> None:
    """Fast DDS's flow-controller thread (`dds.asyn`) spins while a writer's lock is held; at
    SCHED_FIFO on the holder's core the holder never runs again (a livelock: 3 of 12 pinned
    graphs hung), so fastdds.xml puts it back on the default scheduler. The threads that
    receive and time the messages keep the node's priority."""
    child = subprocess.run([sys.executable, '-c', MIDDLEWARE],
                           env=graph_environment(domain_ids(), 7), capture_output=True, text=True,
                           timeout=60, check=True)
    refused, *threads = child.stdout.splitlines()
    if refused:
        pytest.skip(f'this machine grants no real-time priority: {refused}')
    policies: dict[str, set[int]] = {}
    for line in threads:
        name, policy = line.rsplit('|', 1)
        kind = name.split('.')[1] if name.startswith('dds.') else name
        policies.setdefault(kind, set()).add(int(policy))
    assert policies['asyn'] == {os.SCHED_OTHER}
    assert policies['shm'] == policies['udp'] == policies['ev'] == {os.SCHED_FIFO}


def test_no_priority_asked_leaves_the_default_scheduler(monkeypatch: pytest.MonkeyPatch) -> None:
    before = scheduling()
    for value in (None, '0'):
        if value is None:
            monkeypatch.delenv(RT_PRIORITY_ENV, raising=False)
        else:
            monkeypatch.setenv(RT_PRIORITY_ENV, value)
        assert request_rt_priority() is None
        assert scheduling() == before


def test_a_refused_priority_says_why_and_what_is_needed(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_: object) -> None:
        raise PermissionError(1, os.strerror(1))

    monkeypatch.setattr(os, 'sched_setscheduler', refuse)
    monkeypatch.setenv(RT_PRIORITY_ENV, '10')
    reason = request_rt_priority()
    assert reason is not None and 'priority 10 refused' in reason and 'CAP_SYS_NICE' in reason


@pytest.mark.parametrize('value', ['-1', '100', 'ten', '1.5', '\u00b2', ''])
def test_a_value_that_is_no_priority_is_a_configuration_error(
        monkeypatch: pytest.MonkeyPatch, value: str) -> None:
    monkeypatch.setenv(RT_PRIORITY_ENV, value)
    with pytest.raises(ConfigError, match=RT_PRIORITY_ENV):
        request_rt_priority()
