"""Campaign engine: 2 local Dask workers against 1 on the same runs, and the engine's overhead
per run (scheduling, transfer, store) against the run's own time.

Both clusters are started and every worker warmed (imports, numba caches) before the clock
starts: that is a cost per worker, not per run, and is reported apart. The overhead per run
is the campaign's wall time on 1 worker, less the runs' own wall times (measured inside the
worker), divided by the number of runs.

Writes benchmarks/results/campaign.json. Run: .venv/bin/python benchmarks/bench_campaign.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from results_file import write_results

from airship_sil.campaign.engine import dask_client, fly_campaign
from airship_sil.campaign.spec import load_campaign
from airship_sil.campaign.store import ResultStore, schema

#: 8 directions of a 3 m/s wind on 20 s of the sustained-wind lap, both controllers: 16 runs.
CAMPAIGN = '''\
name: bench
scenario: sustained-wind
set:
  duration_s: 20.0
  disturbances.wind.end_s: 20.0
grid:
  disturbances.wind.from_deg: {start: 0.0, stop: 315.0, num: 8}
'''


def warm_worker() -> None:
    """Load the loop and its compiled cores in a worker (what its first run would pay)."""
    from airship_model.scenario import load_scenario
    from airship_sil.loop import run_scenario

    run_scenario(load_scenario('paper', duration_s=0.01), 'usmc')


def fly(workers: int, folder: Path) -> dict[str, float]:
    plan = load_campaign(folder / 'bench.yaml')
    started = time.perf_counter()
    with dask_client(workers, None) as client:
        client.wait_for_workers(workers)
        client.run(warm_worker)
        ready = time.perf_counter()
        store = ResultStore(folder / f'rows-{workers}', schema(plan))
        rows: list[dict] = []
        fly_campaign(plan.cases, plan.spec.success, store, client, rows.append)
        wall = time.perf_counter() - ready
        store.close()
    run_s = sum(row['wall_time_s'] for row in rows)
    assert all(row['status'] == 'ok' for row in rows) and len(rows) == len(plan.cases)
    return {'runs': len(rows), 'wall_time_s': wall, 'cluster_start_and_warm_s': ready - started,
            'sum_of_run_times_s': run_s, 'mean_run_s': run_s / len(rows),
            'overhead_per_run_s': (wall * workers - run_s) / len(rows)}


def main() -> None:
    with tempfile.TemporaryDirectory(prefix='bench-campaign-') as name:
        folder = Path(name)
        (folder / 'bench.yaml').write_text(CAMPAIGN)
        one, two = fly(1, folder), fly(2, folder)
    overhead = one['overhead_per_run_s'] / one['mean_run_s']
    write_results('campaign', {
        'one_worker': one, 'two_workers': two,
        'speedup_2_over_1': one['wall_time_s'] / two['wall_time_s'],
        'target_speedup': 1.8,
        'overhead_fraction_of_run_1_worker': overhead,
        'target_overhead_fraction': 0.05,
        'note': 'speedup and overhead measured in one run; overhead_per_run_s of 2 workers also '
                'holds the slowdown of two runs sharing the machine',
    })


if __name__ == '__main__':
    main()
