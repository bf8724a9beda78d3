"""A study's jobs, run in a local process pool, in this process, or as Ray tasks.

A study builds its grid as jobs of plain values (one per cell: task, agent, seed and what the
worker needs) and a runner that turns one job into its row; :func:`run_jobs` runs them and
collects the rows as they finish. Ray is the optional extra ``mpgrammar[ray]``, imported only
when a Ray address is given.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from experiments.studies.errors import StudyError


def run_jobs(
    jobs: Sequence[Any],
    workers: int,
    ray_address: str | None,
    progress: Callable[[str], None],
    runner: Callable[[Any], dict[str, Any]],
) -> list[dict[str, Any]]:
    """Run the jobs in a process pool (``workers`` > 1), in this process, or on Ray.

    A job is any picklable value with ``task``, ``agent`` and ``seed`` (compare's ``Job``, the
    generalisation's ``GeneralizationJob``), and may name itself in the progress lines by a
    ``label``; its row must hold ``eval_success_rate``.

    A job that raises does not stop the others: its row carries ``error`` (the exception's
    type and message) and the report lists it as failed.
    """
    done: list[dict[str, Any]] = []

    def report(job: Any, row: dict[str, Any] | None, error: BaseException | None) -> None:
        if row is None:
            row = {"agent": job.agent, "task": job.task, "seed": job.seed}
            row["error"] = f"{type(error).__name__}: {error}"
            status = f"FAILED ({row['error']})"
        else:
            status = f"success {row['eval_success_rate']:.2f}"
        done.append(row)
        label = getattr(job, "label", f"{job.task} {job.agent} seed {job.seed}")
        progress(f"[{len(done)}/{len(jobs)}] {label}: {status}")

    if ray_address is not None:
        for job, (row, error) in zip(jobs, _run_on_ray(jobs, ray_address, runner), strict=True):
            report(job, row, error)
    elif workers <= 1:
        for job in jobs:
            try:
                report(job, runner(job), None)
            except Exception as error:  # noqa: BLE001  (reported in the table, not lost)
                report(job, None, error)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(runner, job): job for job in jobs}
            for future in as_completed(futures):
                failure = future.exception()
                report(futures[future], None if failure else future.result(), failure)
    return done


def _run_on_ray(
    jobs: Sequence[Any], address: str, runner: Callable[[Any], dict[str, Any]]
) -> list[tuple[dict[str, Any] | None, BaseException | None]]:
    try:
        import ray
    except ImportError:
        raise StudyError(
            'Ray is not installed: pip install "mpgrammar[ray]" (or run the jobs locally)'
        ) from None
    if not ray.is_initialized():
        try:
            ray.init(address=None if address == "local" else address)
        except ConnectionError as error:
            raise StudyError(f"Ray address {address!r}: no Ray cluster there ({error})") from None
    remote = ray.remote(num_cpus=1)(runner)
    pending = [remote.remote(job) for job in jobs]
    results: list[tuple[dict[str, Any] | None, BaseException | None]] = []
    for reference in pending:
        try:
            results.append((ray.get(reference), None))
        except Exception as error:  # noqa: BLE001
            results.append((None, error))
    return results
