"""One bounded spawn process pool for the sweep runner and the safety campaign: tasks are submitted
a window at a time (``4 × workers`` in flight), results come back as they finish, a dead worker is
a :class:`WorkerError` with the caller's advice, and leaving the generator
early cancels what has not started."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

from .errors import NonholoError


class WorkerError(NonholoError, RuntimeError):
    """A worker process of a local pool died (killed, out of memory, or it could not start: a
    script that calls :func:`~nonholo.sweep.run_sweep` or
    :func:`~nonholo.campaign.run_campaign` with workers needs an ``if __name__ == "__main__":``
    guard, and cannot be read from stdin, since workers are started with ``spawn``). A sweep's
    finished runs are journalled: rerunning it resumes."""


_T = TypeVar("_T")
_R = TypeVar("_R")


def spawn_pool_map(
    fn: Callable[[_T], _R],
    tasks: Iterable[_T],
    workers: int,
    *,
    initializer: Callable[..., Any],
    initargs: tuple[Any, ...],
    died: str,
) -> Iterator[_R]:
    """``fn(task)`` for every task on ``workers`` spawn processes (each set up by
    ``initializer(*initargs)``), yielded in completion order. ``died`` is the message of the
    ``WorkerError`` raised when a worker dies (``BrokenProcessPool``)."""
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=initializer,
        initargs=initargs,
    )
    todo = iter(tasks)
    pending: set[Future[_R]] = set()
    window = 4 * workers

    def fill() -> None:
        for task in todo:
            pending.add(pool.submit(fn, task))
            if len(pending) >= window:
                break

    try:
        fill()
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    result = future.result()
                except BrokenProcessPool as exc:
                    raise WorkerError(died) from exc
                yield result
            fill()
    finally:
        pool.shutdown(wait=not pending, cancel_futures=True)
