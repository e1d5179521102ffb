"""A sweep of plain, picklable task descriptions, run serially or on a Dask cluster.

The same call runs in this process (``client=None``), on a :class:`distributed.LocalCluster` of
this machine (:func:`study_client` without an address), or on any scheduler reachable at an
address, for example one that ``dask-jobqueue`` started on a lab's SLURM machines. Tasks are
mapped with ``client.map`` and gathered with ``as_completed`` under a ``tqdm`` progress bar that
moves as each task finishes; results come back in task order whatever order they finished in.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from tqdm.auto import tqdm

from ..optional import import_optional

#: Workers of the default local cluster (the 2 cores of this machine), one thread each.
LOCAL_WORKERS = 2


def distributed_module():
    """The ``distributed`` module (extra ``study``)."""
    return import_optional("distributed", "distributed", "study")


@contextlib.contextmanager
def study_client(scheduler: str | None = None, workers: int = LOCAL_WORKERS) -> Iterator[Any]:
    """A Dask client: on the scheduler at ``scheduler``, or on a new local cluster.

    The local cluster uses worker processes with one thread each (the tasks hold the GIL), binds
    to 127.0.0.1 only and has no dashboard.

    Args:
        scheduler: Address of an existing scheduler (``tcp://host:8786``), or None for a local one.
        workers: Worker processes of the local cluster.

    Yields:
        A :class:`distributed.Client`, closed (with its local cluster) on exit.
    """
    distributed = distributed_module()
    if scheduler is not None:
        with distributed.Client(scheduler) as client:
            yield client
        return
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield client


def run_sweep(function: Callable[[Any], Any], tasks: Sequence[Any], client: Any | None = None,
              progress: bool = True, description: str = "tasks") -> list[Any]:
    """``[function(task) for task in tasks]``, serially or on a Dask client.

    Args:
        function: A module-level function of one task (importable by the workers).
        tasks: Picklable task descriptions.
        client: A :class:`distributed.Client`, or None to run in this process.
        progress: Show a tqdm bar on standard error, advanced as tasks finish.
        description: Label of the bar.

    Returns:
        The results in task order.

    Raises:
        Exception: The first task error, re-raised here with the worker's traceback.
    """
    bar = tqdm(total=len(tasks), desc=description, disable=not progress, unit="task")
    try:
        if client is None:
            results = []
            for task in tasks:
                results.append(function(task))
                bar.update()
            return results
        distributed = distributed_module()
        futures = client.map(function, list(tasks), pure=False)
        order = {future.key: index for index, future in enumerate(futures)}
        gathered: list[Any] = [None] * len(futures)
        for future in distributed.as_completed(futures):
            gathered[order[future.key]] = future.result()
            bar.update()
        return gathered
    finally:
        bar.close()
