"""Many benchmark runs at once: on this machine's cores by a pool of threads that wait on the
runs' processes (planner_backend.bench.run), or as tasks of a Dask cluster (`scheduler="local"`
starts a `LocalCluster`; an address connects to a running scheduler)."""

from __future__ import annotations

import os
import uuid
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Callable

from kb.errors import BadInput, ServiceUnavailable
from planner_backend.bench.run import RunSpec, execute_run, failed_record, kill_running


def run_specs(specs: list[RunSpec], *, workers: int | None = None, scheduler: str | None = None,
              on_record: Callable[[dict], None] = lambda record: None) -> list[dict]:
    """Execute every spec, `workers` at a time on this machine, or on Dask when `scheduler` is
    "local" (a LocalCluster of `workers` single-threaded workers) or a scheduler address.
    `on_record` sees every record as it arrives; the records come back in the order of `specs`."""
    workers = workers or os.cpu_count() or 1
    records: list[dict | None] = [None] * len(specs)

    def arrived(index: int, record: dict):
        records[index] = record
        on_record(record)

    if scheduler is None:
        with ThreadPoolExecutor(max_workers=workers) as pool:  # the runs are processes; threads wait
            futures = {pool.submit(execute_run, spec): i for i, spec in enumerate(specs)}
            try:
                for future in as_completed(futures):
                    arrived(futures[future], future.result())
            except BaseException:  # interrupted: no run may outlive the campaign
                for future in futures:
                    future.cancel()
                kill_running()
                raise
    else:
        _run_on_dask(specs, workers, scheduler, arrived)
    return records


def _run_on_dask(specs, workers, scheduler, arrived):
    """The runs as Dask tasks. Interrupted, the campaign closes its client (and its LocalCluster);
    runs already started end by their own time limit."""
    try:
        from distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError:  # an install without the extra `dask`
        raise BadInput("runs on Dask need Dask's distributed (pip install 'ontoplan[dask]')",
                       "--scheduler") from None

    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    else:
        cluster = None
    try:
        client = Client(cluster) if cluster is not None else Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise ServiceUnavailable(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    except ValueError as exc:  # an address Dask cannot read: no port, an unknown protocol
        if cluster is not None:
            cluster.close()
        raise BadInput(f"expected a Dask scheduler address (tcp://host:port) or 'local', got "
                       f"{scheduler!r}: {exc}", "--scheduler") from None
    try:
        campaign = uuid.uuid4().hex[:12]  # task keys unique on a scheduler shared by campaigns
        futures = client.map(execute_run, specs, pure=False,
                             key=[f"ontoplan-run-{campaign}-{s.scene_name}-{s.config}-{s.run}"
                                  for s in specs])
        index = {f.key: i for i, f in enumerate(futures)}
        for future in dask_completed(futures):
            i = index[future.key]
            try:
                record = future.result()
            except Exception as exc:  # the worker itself died: the run is lost, the campaign is not
                record = failed_record(specs[i], 0.0, f"Dask worker failed: {exc}")
            arrived(i, record)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

