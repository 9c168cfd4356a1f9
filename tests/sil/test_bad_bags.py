"""Bad bags get a message that names the problem; what can be recovered is analysed."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from mcap.reader import make_reader

from airship_model.scenario import load_scenario
from airship_msgs import contract
from airship_sil.bag import write_run_bag
from airship_sil.cli import DAMAGED_BAG_EXIT, main
from airship_sil.loop import run_scenario

DURATION_S = 0.4


def write_bag(path: Path, skip: tuple[contract.Topic, ...] = (), steps: int | None = None) -> Path:
    """A bag as the recorder writes it, from a short in-process run."""
    log = run_scenario(load_scenario('paper', duration_s=DURATION_S), 'usmc')
    run = {'scenario_source': 'paper', 'duration_s': DURATION_S, 'seed': 0, 'controller': 'usmc'}
    return write_run_bag(log, path, run, skip=skip, steps=steps)


@pytest.fixture(scope='module')
def good_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_bag(tmp_path_factory.mktemp('bags') / 'good')


def analysed_steps(out: Path) -> int:
    """The USMC's steps in the metrics.json that `analyse` wrote into `out`."""
    return json.loads((out / 'metrics.json').read_text())['controllers']['usmc']['steps']


def analyse(capsys: pytest.CaptureFixture[str], bag: Path, out: Path) -> tuple[int, str, str]:
    code = main(['analyse', str(bag), '--out', str(out)])
    captured = capsys.readouterr()
    assert 'Traceback' not in captured.err
    return code, captured.out, captured.err


def test_a_good_bag_is_analysed(good_bag: Path, tmp_path: Path, capsys) -> None:
    code, out, _ = analyse(capsys, good_bag, tmp_path / 'a')
    assert code == 0 and 'note:' not in out
    assert analysed_steps(tmp_path / 'a') == 200


def test_truncated_bag_is_recovered_and_says_how_much_was_lost(good_bag: Path, tmp_path: Path,
                                                               capsys) -> None:
    bag = tmp_path / 'truncated'
    bag.mkdir()
    data = next(good_bag.glob('*.mcap')).read_bytes()
    (bag / 'truncated.mcap').write_bytes(data[: len(data) // 2])         # recorder killed
    shutil.copy(good_bag / 'airship_sil_run.json', bag)
    code, out, _ = analyse(capsys, bag, tmp_path / 'a')
    assert code == 0
    assert 'no metadata.yaml' in out and 'recovered' in out
    steps = analysed_steps(tmp_path / 'a')
    assert 50 < steps < 200 and f'{steps} of 200 steps' in out


def test_a_run_stopped_early_says_where_its_recording_ends(tmp_path: Path, capsys) -> None:
    """A closed bag of a run stopped at step 120 of 200 (Ctrl-C): nothing is said to be lost."""
    code, out, _ = analyse(capsys, write_bag(tmp_path / 'stopped', steps=120), tmp_path / 'a')
    assert code == 0
    assert "120 of 200 steps; the recording ends at 0.240 s of the scenario's 0.4 s" in out
    assert 'missing' not in out and 'lost' not in out


def test_flipped_bytes_in_one_chunk_are_reported_and_the_rest_analysed(
        good_bag: Path, tmp_path: Path, capsys) -> None:
    bag = tmp_path / 'flipped'
    shutil.copytree(good_bag, bag)
    mcap = next(bag.glob('*.mcap'))
    with mcap.open('rb') as stream:
        chunks = sorted(make_reader(stream).get_summary().chunk_indexes,
                        key=lambda chunk: chunk.chunk_start_offset)
    hit = chunks[len(chunks) // 2]
    data = bytearray(mcap.read_bytes())
    middle = hit.chunk_start_offset + hit.chunk_length // 2       # inside its compressed records
    data[middle:middle + 8] = bytes(byte ^ 0xFF for byte in data[middle:middle + 8])
    mcap.write_bytes(bytes(data))
    code, out, err = analyse(capsys, bag, tmp_path / 'a')
    assert code == DAMAGED_BAG_EXIT and '1 damaged chunks' in err and err.count('\n') == 1
    lost = hit.message_end_time - hit.message_start_time
    assert f'chunk at byte {hit.chunk_start_offset}' in out and 'is damaged' in out
    steps_lost = round(lost / 2e6) + 1                             # its span, both ends in
    metrics = json.loads((tmp_path / 'a' / 'metrics.json').read_text())['controllers']['usmc']
    assert metrics['steps'] == 200 - steps_lost                    # truth rows of the others
    assert f'{steps_lost} steps missing before that' in out        # the chunk in the middle
    assert metrics['whole_run']['horizontal_error_m']['max'] is not None


def test_a_closed_bag_cut_short_is_recovered_by_analyse(good_bag: Path, tmp_path: Path,
                                                        capsys) -> None:
    bag = tmp_path / 'cut'
    shutil.copytree(good_bag, bag)
    mcap = next(bag.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) * 2 // 3])           # metadata.yaml still there
    code, out, _ = analyse(capsys, bag, tmp_path / 'a')
    assert code == 0 and 'cut short' in out and 'recovered' in out
    steps = analysed_steps(tmp_path / 'a')
    assert 50 < steps < 200


def test_empty_bag_names_the_problem(tmp_path: Path, capsys) -> None:
    bag = write_bag(tmp_path / 'empty', steps=0)
    code, _, err = analyse(capsys, bag, tmp_path / 'a')
    assert code == 2 and 'no /airship/truth/odom or /airship/estimate/odom messages' in err


def test_directory_without_metadata_names_the_problem(tmp_path: Path, capsys) -> None:
    (tmp_path / 'nothing').mkdir()
    code, _, err = analyse(capsys, tmp_path / 'nothing', tmp_path / 'a')
    assert code == 2 and 'not a bag (no .mcap file)' in err


def test_bag_missing_a_topic_is_analysed_with_a_note(tmp_path: Path, capsys) -> None:
    bag = write_bag(tmp_path / 'partial', skip=(contract.CONTROLLER_STATE,))
    code, out, _ = analyse(capsys, bag, tmp_path / 'a')
    assert code == 0 and 'control/state' in out and 'NaN' in out
