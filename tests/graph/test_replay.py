"""Replay in lockstep: the same controller reproduces the recorded commands exactly, composed
in one process (the default) and one process per node."""

from __future__ import annotations

import json
import signal

from airship_sil.cli import main


def test_replay_reproduces_the_commands_and_the_other_controller_differs(
        start_graph, tmp_path, domain_ids, capsys) -> None:
    graph = start_graph('recorded', duration_s=1.0, kind='usmc')
    graph.wait(timeout_s=240)
    graph.finish()
    bag = graph.directory / 'bag'
    for kind, processes in (('usmc', []), ('usmc', ['--multi-process']), ('smc', [])):
        out = tmp_path / f'replay-{kind}{"-".join(processes)}'
        assert main(['replay', str(bag), '--controller', kind, '--out', str(out), *processes,
                     '--domain-id', str(domain_ids()), '--timeout', '240']) == 0
        assert (out / 'logs' / ('replay.log' if processes else 'loop.log')).exists()
        result = json.loads((out / 'replay.json').read_text())
        assert result['steps'] == result['recorded_steps'] == 500
        if kind == 'usmc':
            assert result['identical'] is True
            assert max(result['max_abs_difference'].values()) == 0.0
        else:
            assert result['identical'] is False
            assert max(result['max_abs_difference'].values()) > 1e-6
    assert 'commands identical: True' in capsys.readouterr().out


def test_a_replay_interrupted_as_it_starts_leaves_no_bag_open(start_graph, tmp_path,
                                                              domain_ids, stopped_command) -> None:
    """Ctrl-C while the composed replay starts (it reads the bag, then its nodes match): exit
    130 in one line, and a bag begun is closed. The loop's process holds the recorder; it was
    killed with the rest after 5 s, its bag left open, before the bag's writer had its own
    RECORDER_CLOSE_S."""
    graph = start_graph('recorded', duration_s=1.0, kind='usmc')
    graph.wait(timeout_s=240)
    graph.finish()
    out = tmp_path / 'replay'
    code, stderr, _ = stopped_command(
        ['replay', str(graph.directory / 'bag'), '--out', str(out),
         '--domain-id', str(domain_ids())],
        ready=(out / 'logs' / 'loop.log').exists,
        stop=lambda process: process.send_signal(signal.SIGINT))
    assert code == 130, stderr
    assert stderr.count('\n') == 1 and stderr.startswith('airship-sil: interrupted: ')
    if (out / 'bag' / 'bag.mcap').exists():
        assert (out / 'bag' / 'metadata.yaml').exists(), stderr
        assert 'its bag closed' in stderr
    else:
        assert 'no bag was written' in stderr
