"""A corpus of malformed inputs: each is refused with exit code 2 and one line that names the
field, without a traceback, and nothing is written (no run directory).

The files are under `malformed/`, one folder per kind (scenario, vehicle, observer and
controller parameter files); each says in its second line what the error must name
(`# expect: ...`). Flags are listed below.
"""

from __future__ import annotations

import errno
import os
import re
from pathlib import Path

import pytest

from airship_model.config import ConfigError
from airship_sil.cli import failure, main
from airship_sil.rundir import claim_run_directory

CORPUS = Path(__file__).with_name('malformed')
PAPER = Path(__file__).parents[2] / 'src' / 'airship_model' / 'scenarios' / 'paper.yaml'


def expectation(path: Path) -> str:
    """The `# expect:` text of a corpus file (binary files: from the name)."""
    if path.stem == 'binary':
        return 'not a text file'
    match = re.search(rb'^# expect: (.*)$', path.read_bytes(), flags=re.MULTILINE)
    assert match, f'{path}: no "# expect:" line'
    return match.group(1).decode()


def refused(argv: list[str], out: Path, expected: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(['run', '--in-process', '--quiet', '--out', str(out), *argv])
    captured = capsys.readouterr()
    assert code == 2, (argv, captured.err)
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith('airship-sil: error: ') and 'Traceback' not in captured.err
    assert expected in lines[0], (expected, lines[0])
    assert not out.exists(), f'{out} was written'


def corpus(kind: str) -> list[Path]:
    return sorted((CORPUS / kind).glob('*.yaml'))


def test_the_corpus_has_at_least_40_files() -> None:
    kinds = ('scenarios', 'vehicles', 'observer', 'controller')
    assert sum(len(corpus(kind)) for kind in kinds) >= 40


@pytest.mark.parametrize('path', corpus('scenarios'), ids=lambda p: p.stem)
def test_malformed_scenario(path: Path, tmp_path: Path, capsys) -> None:
    refused(['--scenario', str(path)], tmp_path / 'run', expectation(path), capsys)


@pytest.mark.parametrize('path', corpus('vehicles'), ids=lambda p: p.stem)
def test_malformed_vehicle(path: Path, tmp_path: Path, capsys) -> None:
    scenario = tmp_path / 'scenario.yaml'
    scenario.write_text(PAPER.read_text().replace('vehicle: default', f'vehicle: {path}'))
    refused(['--scenario', str(scenario)], tmp_path / 'run', expectation(path), capsys)


@pytest.mark.parametrize('path', corpus('observer'), ids=lambda p: p.stem)
def test_malformed_observer_parameters(path: Path, tmp_path: Path, capsys) -> None:
    refused(['--observer-params', str(path), '--duration', '1'], tmp_path / 'run',
            expectation(path), capsys)


@pytest.mark.parametrize('path', corpus('controller'), ids=lambda p: p.stem)
def test_malformed_controller_parameters(path: Path, tmp_path: Path, capsys) -> None:
    refused(['--controller-params', str(path), '--duration', '1'], tmp_path / 'run',
            expectation(path), capsys)


FLAGS = {
    'duration_nan': (['--duration', 'nan'], '--duration'),
    'duration_inf': (['--duration', 'inf'], '--duration'),
    'duration_negative': (['--duration', '-5'], '--duration'),
    'duration_text': (['--duration', 'ten'], '--duration'),
    'seed_negative': (['--seed', '-1'], '--seed'),
    'seed_fraction': (['--seed', '1.5'], '--seed'),
    'domain_id_negative': (['--domain-id', '-1'], '--domain-id'),
    'domain_id_300': (['--domain-id', '300'], '--domain-id'),
    'stall_timeout_zero': (['--stall-timeout', '0'], '--stall-timeout'),
    'timeout_nan': (['--timeout', 'nan'], '--timeout'),
    'watchdog_timeout_inf': (['--watchdog-timeout', 'inf'], '--watchdog-timeout'),
    'unknown_flag': (['--speed', '3'], '--speed'),
    'controller_unknown': (['--controller', 'pid'], '--controller'),
    'scenario_missing': (['--scenario', 'no_such.yaml'], 'no_such.yaml'),
    'scenario_a_directory': (['--scenario', str(CORPUS)], 'a directory, not a scenario file'),
    'telemetry_with_both': (['--source', 'telemetry'], '--controller'),
}


@pytest.mark.parametrize('case', sorted(FLAGS))
def test_malformed_flags(case: str, tmp_path: Path, capsys) -> None:
    argv, expected = FLAGS[case]
    refused(argv, tmp_path / 'run', expected, capsys)


def test_an_existing_run_directory_is_refused_and_kept(tmp_path: Path, capsys) -> None:
    out = tmp_path / 'run'
    out.mkdir()
    (out / 'run.json').write_text('{"the": "first run"}\n')
    code = main(['run', '--in-process', '--quiet', '--duration', '1', '--out', str(out)])
    err = capsys.readouterr().err
    assert code == 2 and 'exists and is not empty' in err and err.count('\n') == 1
    assert (out / 'run.json').read_text() == '{"the": "first run"}\n'
    assert sorted(p.name for p in out.iterdir()) == ['run.json']


def test_a_file_as_the_run_directory_is_refused_and_kept(tmp_path: Path, capsys) -> None:
    out = tmp_path / 'notes.txt'
    out.write_text('mine\n')
    code = main(['run', '--in-process', '--quiet', '--duration', '1', '--out', str(out)])
    err = capsys.readouterr().err
    assert code == 2 and 'a file, not a directory' in err and err.count('\n') == 1
    assert out.read_text() == 'mine\n'


def test_two_runs_started_at_once_do_not_share_a_directory(tmp_path: Path) -> None:
    """Both find the directory empty; the one that claims it second is refused and writes
    nothing over the first's record."""
    out = tmp_path / 'run'
    claim_run_directory(out)
    (out / 'run.json').write_text('{"the": "first run"}\n')
    with pytest.raises(ConfigError, match='another run writes into it'):
        claim_run_directory(out)
    assert (out / 'run.json').read_text() == '{"the": "first run"}\n'


@pytest.mark.parametrize('path', corpus('campaigns'), ids=lambda p: p.stem)
def test_malformed_campaign(path: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / 'campaign'
    code = main(['campaign', str(path), '--out', str(out), '--quiet'])
    captured = capsys.readouterr()
    assert code == 2, captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('airship-sil: error: '), captured.err
    assert expectation(path) in lines[0], (expectation(path), lines[0])
    assert not out.exists(), f'{out} was written'


def test_a_full_disk_is_one_line_that_says_what_to_do() -> None:
    message, code = failure(OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
    assert code == 1 and '\n' not in message
    assert message == 'No space left on device; free some space or give an --out on another disk'


@pytest.mark.parametrize('what', ['missing', 'mcap_file', 'no_mcap', 'never_closed',
                                  'no_controller'])
def test_replay_of_what_is_not_a_closed_bag_is_one_line(what: str, tmp_path: Path, capsys) -> None:
    bag = tmp_path / 'bag'
    if what == 'mcap_file':                          # the bag's file instead of its folder
        bag.mkdir()
        bag = bag / 'bag.mcap'
        bag.write_bytes(b'\x89MCAP0\r\n')
    elif what != 'missing':
        bag.mkdir()
    if what in ('never_closed', 'no_controller'):
        (bag / 'bag.mcap').write_bytes(b'\x89MCAP0\r\n')
    if what == 'no_controller':                      # closed, by another recorder than ours
        (bag / 'metadata.yaml').write_text('rosbag2_bagfile_information: {version: 9}\n')
    code = main(['replay', str(bag), '--out', str(tmp_path / 'replay')])
    err = capsys.readouterr().err
    expected = {'missing': 'no such bag directory',
                'mcap_file': f'a file, not a bag directory (give the folder that holds it, '
                             f'{bag.parent})', 'no_mcap': 'not a bag',
                'never_closed': 'airship-sil recover', 'no_controller': 'give --controller'}[what]
    assert code == 2 and expected in err and err.count('\n') == 1
    assert not (tmp_path / 'replay').exists()


def test_an_analysis_into_a_file_is_refused(tmp_path: Path, capsys) -> None:
    taken = tmp_path / 'notes.txt'
    taken.write_text('mine\n')
    code = main(['analyse', str(tmp_path / 'bag'), '--out', str(taken)])
    err = capsys.readouterr().err
    assert code == 2 and 'is a file' in err and err.count('\n') == 1
    assert taken.read_text() == 'mine\n'


@pytest.mark.parametrize(('flags', 'said'), [
    (['--multi-process'], '--multi-process is for the node graph'),
    (['--realtime', '--domain-id', '7'], '--realtime and --domain-id are for the node graph'),
    (['--source', 'telemetry', '--controller', 'usmc'], '--source telemetry is for the node graph'),
])
def test_in_process_with_a_flag_of_the_node_graph_is_refused_in_one_line(
        flags: list[str], said: str, tmp_path: Path, capsys) -> None:
    """The in-process loop has no graph to spread, pace, put on a domain or feed from a vehicle:
    such a flag was ignored (telemetry failed on domain -1) and is now refused."""
    out = tmp_path / 'run'
    code = main(['run', '--in-process', *flags, '--out', str(out)])
    err = capsys.readouterr().err
    assert code == 2 and said in err and err.count('\n') == 1, err
    assert not out.exists()
