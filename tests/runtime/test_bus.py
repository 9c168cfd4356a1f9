"""The intra-process bus of a composed graph: order, no recursion, padding, yielding."""

from __future__ import annotations

import time

import pytest

from airship_msgs import contract
from airship_runtime import bus as bus_module
from airship_runtime.bus import LocalBus, on_bus
from airship_runtime.topology import RECORDER, topology

LOOP = ('observer', 'controller', 'trajectory_generator', 'simulator')


def test_deliveries_are_first_in_first_out_and_never_nested() -> None:
    bus = LocalBus(['a', 'b'])
    seen: list[tuple[str, bytes, int]] = []
    depth = 0

    def relay(topic: str, onward: str | None):
        def reader(data: bytes) -> None:
            nonlocal depth
            depth += 1
            seen.append((topic, data, depth))
            if onward is not None:
                bus.publish(onward, data)
                bus.drain()                       # inside a drain: returns at once
            depth -= 1
        return reader

    bus.subscribe('x', relay('x', 'y'))
    bus.subscribe('y', relay('y', None))
    bus.subscribe('z', relay('z', None))
    bus.publish('x', b'\x00\x01\x00\x00')
    bus.publish('z', b'\x00\x01\x00\x00')
    bus.drain()
    assert [topic for topic, _, _ in seen] == ['x', 'z', 'y']   # y queued behind z
    assert {level for _, _, level in seen} == {1}


def test_bytes_arrive_padded_to_four_as_through_the_middleware() -> None:
    bus = LocalBus(['a'])
    got: list[bytes] = []
    bus.subscribe('t', got.append)
    bus.publish('t', b'\x00\x01\x00\x00abcdef')             # 10 bytes
    bus.publish('t', b'\x00\x01\x00\x00abcd')               # 8: as it is
    bus.publish('nobody', b'\x00')                          # no reader: dropped
    bus.drain()
    assert got == [b'\x00\x01\x00\x00abcdef\x00\x00', b'\x00\x01\x00\x00abcd']


def test_a_long_drain_gives_the_thread_back_and_asks_to_be_resumed(monkeypatch) -> None:
    monkeypatch.setattr(bus_module, 'DRAIN_BUDGET_S', 0.001)
    bus = LocalBus(['a'])
    woken: list[int] = []
    bus.wake = lambda: woken.append(1)

    def slow_echo(data: bytes) -> None:               # a ring that never ends by itself
        time.sleep(0.0002)
        bus.publish('t', data)

    bus.subscribe('t', slow_echo)
    bus.publish('t', b'\x00\x01\x00\x00')
    bus.drain()
    assert woken == [1]                               # one drain, one request to go on
    bus.wake = None
    bus.unsubscribe('t', slow_echo)
    assert not bus.has_readers('t')


def test_a_topic_is_carried_only_if_every_writer_is_in_the_process() -> None:
    recorded = topology('simulator', recorded=True)
    composed = LocalBus((*LOOP, RECORDER))
    assert composed.carries(recorded.writer_names(contract.ODOM.name))
    assert composed.carries(recorded.writer_names(contract.DIAGNOSTICS.name))
    assert not LocalBus(LOOP).carries(recorded.writer_names(contract.DIAGNOSTICS.name))
    assert not composed.carries(())                  # written from outside (a vehicle)
    assert on_bus(composed, recorded, contract.REFERENCE.name)
    assert not on_bus(None, recorded, contract.REFERENCE.name)          # one node a process
    assert not on_bus(composed, topology('telemetry'), contract.ODOM.name)   # from the vehicle
    assert not LocalBus(['observer']).carries(recorded.writer_names(contract.ACTUATORS.name))
    # The start barrier counts only the readers outside the process.
    assert recorded.readers(contract.ACTUATORS, besides=composed.nodes) == 0
    assert recorded.readers(contract.ACTUATORS, besides=frozenset(LOOP)) == 1   # the recorder
    assert recorded.readers(contract.ACTUATORS, besides=frozenset({'observer'})) == 2


def test_a_drain_within_its_budget_delivers_everything(monkeypatch) -> None:
    monkeypatch.setattr(bus_module, 'DRAIN_BUDGET_S', 10.0)
    bus = LocalBus(['a'])
    count = 0

    def countdown(data: bytes) -> None:
        nonlocal count
        count += 1
        if count < 1000:
            bus.publish('t', data)

    bus.subscribe('t', countdown)
    bus.wake = lambda: pytest.fail('no resume needed')
    bus.publish('t', b'\x00\x01\x00\x00')
    bus.drain()
    assert count == 1000


def test_a_deferred_reader_gets_every_message_in_order_after_the_loop_and_never_far_behind(
        monkeypatch) -> None:
    # One drain for the whole run: its wall-clock budget (5 ms) is not what this test is about,
    # and a slow machine ran out of it after 415 of the 500 steps.
    monkeypatch.setattr(bus_module, 'DRAIN_BUDGET_S', 10.0)
    bus = LocalBus(['loop', RECORDER])
    order: list[str] = []
    recorded: list[bytes] = []
    steps = 0

    def simulator(data: bytes) -> None:               # the loop's cycle: each command, a step
        nonlocal steps
        order.append('step')
        steps += 1
        if steps < 500:
            bus.publish('odom', bytes([0, 1, 0, 0, steps % 256, 0, 0, 0]))

    def controller(data: bytes) -> None:
        order.append('command')
        bus.publish('command', data)

    def recorder(data: bytes) -> None:
        order.append('record')
        recorded.append(data)
        assert len(bus._deferred) < bus_module.DEFERRED_MAX      # never far behind

    bus.subscribe('odom', controller)
    bus.subscribe('command', simulator)
    for topic in ('odom', 'command'):
        bus.subscribe(topic, recorder, deferred=True)
    bus.publish('odom', bytes([0, 1, 0, 0, 0, 0, 0, 0]))
    bus.drain()
    assert steps == 500
    # Every message, in publishing order: odom k, command k, odom k+1, ...
    assert recorded == [bytes([0, 1, 0, 0, k % 256, 0, 0, 0]) for k in range(500) for _ in (0, 1)]
    assert order[:3] == ['command', 'step', 'command']       # the loop first ...
    assert order.count('record') == 1000 and order[-1] == 'record'   # ... then what waited

    # In real time the loop's queue empties after each step: the recorder follows at once.
    order.clear()
    bus.publish('command', bytes([0, 1, 0, 0, 9, 0, 0, 0]))
    bus.drain()
    assert order == ['step', 'record']
