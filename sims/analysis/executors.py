"""Where sweep batches run: local processes or a Dask cluster (one interface, ``map_unordered``)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from sims.errors import UserError


class LocalExecutor:
    """Batches on local processes (``jobs > 1``) or in this process (``jobs == 1``)."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs

    def map_unordered(self, fn: Callable, tasks: list[tuple]) -> Iterable[Any]:
        """Yield ``fn(*task)`` results as they finish."""
        if self.jobs <= 1 or len(tasks) <= 1:
            for task in tasks:
                yield fn(*task)
            return
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        with ProcessPoolExecutor(max_workers=self.jobs, mp_context=context) as pool:
            futures = [pool.submit(fn, *task) for task in tasks]
            for future in as_completed(futures):
                yield future.result()


class DaskExecutor:
    """Batches on a Dask distributed cluster at ``scheduler`` (``tcp://HOST:PORT``)."""

    def __init__(self, scheduler: str) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise UserError(
                "--scheduler needs Dask: pip install 'tractor-sim[dask]' (dask[distributed])"
            ) from None
        try:
            self.client = Client(scheduler, timeout="10s")
        except OSError as err:
            raise UserError(f"--scheduler {scheduler}: cannot connect ({err})") from None

    def map_unordered(self, fn: Callable, tasks: list[tuple]) -> Iterable[Any]:
        """Yield ``fn(*task)`` results as they finish on the cluster."""
        from distributed import as_completed

        futures = [self.client.submit(fn, *task, pure=False) for task in tasks]
        for future in as_completed(futures):
            yield future.result()

    def close(self) -> None:
        """Disconnect from the cluster."""
        self.client.close()
