"""Fixtures of the graph's integration tests: graphs on domain ids of their own, always stopped."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_sil.graph import START_TIMEOUT_S, Graph, graph_parameters, parameter_file

GUST = Path(__file__).with_name('gust.yaml')

StartGraph = Callable[..., Graph]
#: The stall timeout of the tests' graphs: on a fresh clone a node's first steps compile for
#: tens of seconds on a slow day (2026-12-17), past the runner's default 5 s; the stall test sets
#: its own.
FIRST_STEPS_S = 120.0


def _starter(root: Path, graphs: list[Graph], next_domain_id: Callable[[], int]) -> StartGraph:
    def start(name: str, *, duration_s: float, kind: str = 'usmc', compose: bool = False,
              seed: int = 0, scenario: str | Path = GUST,
              recorder: dict[str, object] | None = None, domain_id: int | None = None,
              stall_timeout_s: float = FIRST_STEPS_S,
              start_timeout_s: float = START_TIMEOUT_S) -> Graph:
        directory = root / name
        directory.mkdir(parents=True)
        loaded = load_scenario(scenario, duration_s=duration_s, seed=seed)
        parameters = graph_parameters(str(scenario), loaded, load_observer_config(),
                                      load_controller_config(kind=kind), directory / 'bag')
        parameters['recorder'].update(recorder or {})
        graph = Graph(directory, parameter_file(directory / 'ros_parameters.yaml', parameters),
                      domain_id if domain_id is not None else next_domain_id(), compose=compose,
                      stall_timeout_s=stall_timeout_s, start_timeout_s=start_timeout_s)
        graphs.append(graph)
        graph.start()
        return graph
    return start


@pytest.fixture
def start_graph(tmp_path: Path, domain_ids: Callable[[], int]) -> Iterator[StartGraph]:
    """start_graph(name, duration_s=..., kind=..., compose=..., domain_id=...,
    stall_timeout_s=..., start_timeout_s=...) -> a running Graph; every process is stopped at
    teardown."""
    graphs: list[Graph] = []
    yield _starter(tmp_path, graphs, domain_ids)
    for graph in graphs:
        graph.stop()


@pytest.fixture(scope='module')
def start_module_graph(tmp_path_factory: pytest.TempPathFactory, domain_ids: Callable[[], int]
                       ) -> Iterator[StartGraph]:
    graphs: list[Graph] = []
    yield _starter(tmp_path_factory.mktemp('graphs'), graphs, domain_ids)
    for graph in graphs:
        graph.stop()
