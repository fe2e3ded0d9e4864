"""Where a sweep's cases run: in this process, a local process pool, or a Dask cluster."""

from __future__ import annotations

import dataclasses
import os
import pathlib
from collections.abc import Callable, Iterable
from typing import Any

from arcpath.planner.errors import EXIT_INPUT, ArcpathError
from arcpath.planner.generate import RandomSceneParams

from .cases import Case, build_scene
from .rows import run_case

__all__ = ["CONNECT_TIMEOUT", "WORKER_WAIT", "MissingExtraError", "SchedulerError", "run_sweep"]

#: How long (s) a sweep waits for a Dask cluster to have at least one worker.
WORKER_WAIT = 60.0
#: How long (s) connecting to a Dask scheduler may take.
CONNECT_TIMEOUT = 20.0


class MissingExtraError(ArcpathError):
    """An optional dependency is not installed (the message names the extra)."""

    exit_code = EXIT_INPUT


class SchedulerError(ArcpathError):
    """The Dask scheduler cannot be reached or has no workers."""

    exit_code = EXIT_INPUT


def _portable(case: Case) -> Case:
    """The case with its scene file's text attached, so it runs where the file is not."""
    if isinstance(case.scene, RandomSceneParams) or case.scene_text is not None:
        return case
    build_scene(case)  # a one-line SceneError here rather than on every worker
    return dataclasses.replace(case, scene_text=pathlib.Path(case.scene).read_text(encoding="utf-8"))


def _run_local(cases: list[Case], workers: int, report: Callable[[int, dict], None]) -> None:
    if workers == 1 or len(cases) <= 1:
        for i, case in enumerate(cases):
            report(i, run_case(case))
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=min(workers, len(cases)))
    try:
        futures = {pool.submit(run_case, case): i for i, case in enumerate(cases)}
        for future in as_completed(futures):
            report(futures[future], future.result())
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def _run_dask(cases: list[Case], address: str, report: Callable[[int, dict], None]) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise MissingExtraError(
            "running on a Dask cluster needs dask.distributed, which is not installed: "
            "pip install -e '.[dask]' (the dask extra)"
        ) from None
    from distributed.comm import parse_address
    from distributed.comm.registry import get_backend

    try:  # a malformed address fails here at once (the Client would only fail on closing it)
        scheme, location = parse_address(address)
        get_backend(scheme)
        if not location:
            raise ValueError("no host")
    except (ValueError, TypeError) as err:
        raise SchedulerError(f"not a Dask scheduler address: {address!r} ({_first_line(err)})") from None
    cases = [_portable(case) for case in cases]
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, ValueError, TypeError) as err:
        raise SchedulerError(f"cannot connect to the Dask scheduler at {address}: {_first_line(err)}") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except (TimeoutError, OSError):
            raise SchedulerError(f"the Dask scheduler at {address} has no workers (waited {WORKER_WAIT:g} s)") from None
        futures = client.map(run_case, cases, pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in as_completed(futures, loop=client.loop):
                report(index[future.key], future.result())
        except BaseException:
            client.cancel(futures)
            raise


def run_sweep(
    cases: Iterable[Case],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every case with :func:`run_case`; the rows in case order.

    Parameters
    ----------
    cases : the cases
    workers : processes of the local pool (default ``os.cpu_count()``); 1
        runs the cases one after another in this process
    scheduler : address of an existing Dask distributed scheduler (e.g.
        ``"tcp://10.0.0.5:8786"``) to run the cases on instead; its workers
        need arcpath installed (the same version). Needs the ``dask`` extra.
    progress : optional ``callable(done, total)``, called after each case finishes

    Raises
    ------
    MissingExtraError : ``scheduler`` given but dask.distributed is not installed
    SchedulerError : the scheduler cannot be reached, or no worker joins it
    ValueError : ``workers`` is not a positive integer
    """
    cases = list(cases)
    for k, case in enumerate(cases, 1):
        if not isinstance(case, Case):
            raise TypeError(f"run_sweep: cases[{k}] is a {type(case).__name__}, expected a Case")
    if scheduler is None:
        workers = (os.cpu_count() or 1) if workers is None else workers
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"run_sweep: workers must be an integer >= 1, got {workers!r}")
    rows: list[dict[str, Any] | None] = [None] * len(cases)
    done = 0

    def report(i: int, row: dict[str, Any]) -> None:
        nonlocal done
        rows[i] = row
        done += 1
        if progress is not None:
            progress(done, len(cases))

    if scheduler is not None:
        _run_dask(cases, scheduler, report)
    else:
        assert workers is not None, "filled in and checked above when there is no scheduler"
        _run_local(cases, workers, report)
    return rows  # type: ignore[return-value]  # every slot is filled
