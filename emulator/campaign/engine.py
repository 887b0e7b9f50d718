"""Engines behind the campaign: anything shaped like ``concurrent.futures.Executor``.

The campaign only calls ``submit`` and waits on the futures it gets back; an engine is
a context manager that yields such an executor. Dask (``distributed``) is the default:
a LocalCluster of worker processes with one thread each, or an existing cluster's
scheduler. A plain process pool plugs in the same way; another engine (Ray's
executor, say) is one more entry in ``ENGINES``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from typing import Any


class EngineError(RuntimeError):
    """The engine could not be started or reached; the message says which and why."""


def default_workers() -> int:
    return os.cpu_count() or 1


def _probe(address: str) -> None:
    """Dask retries a refused connection until its timeout (10 s); a TCP scheduler that
    refuses, or whose host does not resolve, is told at once."""
    scheme, sep, rest = address.rpartition("://")
    if (sep and scheme != "tcp") or ":" not in rest:
        return  # tls://, inproc://, a bare name: left to Dask
    host, _, port = rest.rpartition(":")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=2.0).close()
    except ValueError:
        return  # not a port number: Dask's own message says so
    except OSError as e:
        raise OSError(f"{e.strerror or e}") from None


@contextlib.contextmanager
def dask_engine(workers: int | None = None, scheduler: str | None = None) -> Iterator[Executor]:
    from distributed import Client, LocalCluster

    cluster: Any = None
    try:
        if scheduler is not None:
            _probe(scheduler)
            client = Client(scheduler, timeout="10s")
        else:
            # the scheduler's HTTP server on a free port: campaigns side by side do not clash
            cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1,
                                   processes=True, dashboard_address=":0",
                                   # a run's error comes back as its row; what the workers
                                   # log at ERROR is a heartbeat racing the cluster's close
                                   # (a CommClosedError traceback after a finished campaign)
                                   silence_logs=logging.CRITICAL)
            client = Client(cluster)
    except (OSError, TimeoutError) as e:
        where = f"scheduler {scheduler}" if scheduler else "a local Dask cluster"
        if cluster is not None:
            cluster.close()
        raise EngineError(f"cannot reach {where}: {e}") from None
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def process_engine(workers: int | None = None, scheduler: str | None = None) -> Iterator[Executor]:
    if scheduler is not None:
        raise EngineError("--scheduler needs the dask engine")
    pool = ProcessPoolExecutor(max_workers=workers or default_workers())
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


ENGINES: dict[str, Callable[..., contextlib.AbstractContextManager[Executor]]] = {
    "dask": dask_engine,
    "processes": process_engine,
}
