"""Running the runs of a sweep: the task a worker executes, and the backends that farm tasks out.

A task is ``(run_id, params, seed)``; a worker holds the base document (set once per worker
process, or scattered once to a Dask cluster) and returns a *record*: ``{"run_id", "params",
"seed", "runs": [{"controller", "kind", "robot", ["agent",] "metrics"}]}``, or ``"error"`` (the
error's class and message) in place of ``"runs"`` when the run fails. Records are plain JSON
data, so every backend gives the same bits. Backends yield records as runs finish, in any order;
the caller journals and sorts them.

- ``"process"``: a local :class:`concurrent.futures.ProcessPoolExecutor` (``spawn`` start: the
  native module's thread pool does not survive a fork);
- ``"dask"``: a ``distributed.Client`` of a scheduler address (``tls://`` with a
  ``distributed.security.Security``), or ``"local"``: a ``LocalCluster`` started for the sweep;
- ``"serial"``: in the calling process, one run after the other (debugging, tiny sweeps).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

from .._pool import WorkerError, spawn_pool_map
from ..errors import ParameterError
from .spec import apply_values

__all__ = ["BACKENDS", "WorkerError", "dask_security", "execute", "iter_records"]

BACKENDS = ("process", "dask", "serial")

Task = tuple[str, dict[str, Any], "int | None"]

_BASE: dict[str, Any] | None = None  # the base document of a process-pool worker


def _one_line(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return ": ".join(lines[:1] + lines[-1:] if len(lines) > 1 else lines) or type(exc).__name__


def execute(base: Mapping[str, Any], task: Task) -> dict[str, Any]:
    """Runs one task on ``base``: the document with the task's values → TOML
    (``Scenario.from_dict(doc).to_toml()``) → ``Scenario.from_toml(text).run()``. Any exception
    becomes the record's ``"error"`` (``"ParameterError: controllers[0].gains: must be > 0"``): a
    failing run never stops a sweep."""
    import nonholo

    run_id, params, seed = task
    record: dict[str, Any] = {"run_id": run_id, "params": params, "seed": seed}
    try:
        doc = apply_values(base, params, seed)
        text = nonholo.Scenario.from_dict(doc).to_toml()
        result = nonholo.Scenario.from_toml(text).run()
        runs = []
        for run in result.runs:
            row: dict[str, Any] = {"controller": run.controller, "kind": run.kind, "robot": run.robot}
            if run.agent is not None:
                row["agent"] = run.agent
            row["metrics"] = {k: float(v) for k, v in sorted(run.metrics.items())}
            runs.append(row)
        record["runs"] = runs
    except Exception as exc:  # a failing run is a row of the table, never the end of the sweep
        record["error"] = f"{type(exc).__name__}: {_one_line(exc)}"
    return record


def _init_worker(base: dict[str, Any]) -> None:
    """A process-pool worker: keeps the base document; one native thread unless told otherwise."""
    global _BASE
    _BASE = base
    os.environ.setdefault("RAYON_NUM_THREADS", "1")


def _execute_in_worker(task: Task) -> dict[str, Any]:
    assert _BASE is not None, "the worker was not initialised"
    return execute(_BASE, task)


def iter_records(
    base: dict[str, Any],
    tasks: Iterable[Task],
    *,
    backend: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    security: Any = None,
) -> Iterator[dict[str, Any]]:
    """The records of ``tasks`` as they finish (any order) on ``backend``. At most a few tasks per
    worker are in flight, so a large sweep is never submitted at once."""
    if backend not in BACKENDS:
        raise ParameterError(f"backend: unknown backend {backend!r}, expected one of {', '.join(BACKENDS)}")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers: must be >= 1, got {workers}")
    if backend == "serial":
        return (execute(base, task) for task in tasks)
    if backend == "process":
        return _process_records(base, tasks, workers or os.cpu_count() or 1)
    return _dask_records(base, tasks, scheduler or "local", workers, security)


def _process_records(base: dict[str, Any], tasks: Iterable[Task], workers: int) -> Iterator[dict[str, Any]]:
    return spawn_pool_map(
        _execute_in_worker,
        tasks,
        workers,
        initializer=_init_worker,
        initargs=(base,),
        died="a worker process of the sweep died (killed, out of memory, or it could not start: a script "
        'calling run_sweep needs an `if __name__ == "__main__":` guard); the finished runs are '
        "journalled, rerun to resume",
    )


def _distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise ImportError(
            "the dask backend needs dask.distributed: install it with `pip install nonholo[distributed]`"
        ) from exc
    return distributed


def dask_security(
    scheduler: str | None,
    tls_ca_file: str | None = None,
    tls_cert: str | None = None,
    tls_key: str | None = None,
) -> Any:
    """The ``distributed.security.Security`` of a ``tls://`` scheduler (``None`` without TLS
    options): the CA file, the client certificate and key, encryption required."""
    given = {"tls_ca_file": tls_ca_file, "tls_cert": tls_cert, "tls_key": tls_key}
    if not any(given.values()):
        return None
    if scheduler is None or not scheduler.startswith("tls://"):
        raise ParameterError(f"tls: the TLS options need a tls:// scheduler address, got {scheduler!r}")
    missing = [k for k, v in given.items() if not v]
    if missing:
        raise ParameterError(f"{missing[0]}: required with the other TLS options (give all three)")
    for key, value in given.items():
        if not os.path.isfile(str(value)):
            raise ParameterError(f"{key}: {value!r} is not a file")
    _distributed()
    from distributed.security import Security

    return Security(  # type: ignore[no-untyped-call, unused-ignore]
        tls_ca_file=tls_ca_file,
        tls_client_cert=tls_cert,
        tls_client_key=tls_key,
        require_encryption=True,
    )


def _dask_records(
    base: dict[str, Any], tasks: Iterable[Task], scheduler: str, workers: int | None, security: Any
) -> Iterator[dict[str, Any]]:
    distributed = _distributed()
    cluster = None
    if scheduler == "local":
        cluster = distributed.LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        client = distributed.Client(cluster)
    else:
        client = distributed.Client(scheduler, security=security)
    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        window = 64 * n_workers
        [base_future] = client.scatter([base], broadcast=True)
        finished = distributed.as_completed(with_results=True)
        todo = iter(tasks)
        in_flight = 0

        def submit(task: Task) -> None:
            finished.add(
                client.submit(execute, base_future, task, key=f"nonholo-sweep-{task[0]}", pure=False)
            )

        for task in todo:
            submit(task)
            in_flight += 1
            if in_flight >= window:
                break
        for future, record in finished:
            future.release()
            in_flight -= 1
            yield record
            for task in todo:
                submit(task)
                in_flight += 1
                if in_flight >= window:
                    break
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
