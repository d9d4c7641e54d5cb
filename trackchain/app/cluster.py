"""A Dask cluster for independent runs (sweeps, ensembles)."""

from __future__ import annotations

from trackchain.errors import InputError


def client(scheduler: str | None, workers: int):
    """(``dask.distributed.Client``, cluster or None): of the existing scheduler at
    ``scheduler``, or of a new local cluster of ``workers`` processes with one thread each
    (close the client, then the cluster)."""
    import logging

    from dask.distributed import Client, LocalCluster

    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout="10s"), None
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(f"scheduler = {scheduler!r}: cannot connect ({exc})") from exc
