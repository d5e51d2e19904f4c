"""Where the poses of a benchmark run: this process, a local process pool, or a Ray cluster.

Every backend runs the same :func:`~tslp_core.benchmark.pose.run_pose` on the same tasks with
the same seeds, so for one configuration they give identical numbers; they differ only in speed.
Outcomes are yielded as they finish (in any order), so the caller can store each at once.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial

from tslp_core.benchmark.config import BenchmarkConfig
from tslp_core.benchmark.pose import PoseOutcome, run_pose
from tslp_core.errors import InputError
from tslp_core.sweep import PoseTask, one_thread_each

BACKENDS = ("local", "ray")
RAY_CONNECT_TIMEOUT_S = 10.0
RAY_TASK_RETRIES = 3
"""A Ray task whose worker dies (killed, out of memory, node lost) is run again this many times."""


def run_poses(tasks: Sequence[PoseTask], config: BenchmarkConfig, cache_dir: str | None) -> list[PoseOutcome]:
    """A batch of poses, one after the other (the body of a Ray task)."""
    return [run_pose(task, config, cache_dir) for task in tasks]


def local_outcomes(
    tasks: Sequence[PoseTask], config: BenchmarkConfig, cache_dir: str | None, *, workers: int
) -> Iterator[PoseOutcome]:
    """In this process (``workers=1``) or in a pool of processes, one pose per job."""
    work = partial(run_pose, config=config, cache_dir=cache_dir)
    if workers == 1:
        yield from map(work, tasks)
        return
    pool = ProcessPoolExecutor(max_workers=workers, initializer=one_thread_each)
    try:
        for future in as_completed([pool.submit(work, task) for task in tasks]):
            yield future.result()
    finally:  # interrupted (Ctrl-C, SIGTERM): drop the poses not started, not run them all first
        pool.shutdown(wait=True, cancel_futures=True)


def check_ray_address(address: str) -> None:
    """Fail within seconds, not after Ray's own minutes of retries, if nothing listens there."""
    if address == "auto":
        return
    target = address.removeprefix("ray://")
    default_port = 10001 if address.startswith("ray://") else 6379
    host, _, port = target.rpartition(":") if ":" in target else (target, "", str(default_port))
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=RAY_CONNECT_TIMEOUT_S):
            pass
    except ValueError:
        raise InputError(f"--ray-address {address!r} is not HOST:PORT (for example 10.0.0.5:6379 or ray://head:10001)") from None
    except OSError as exc:
        reason = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise InputError(
            f"cannot reach a Ray cluster at {address} ({reason}); start one with `ray start --head` "
            "or leave out --ray-address to run Ray on this machine"
        ) from None


def ray_outcomes(
    tasks: Sequence[PoseTask], config: BenchmarkConfig, cache_dir: str | None, *, workers: int,
    address: str | None, batch_size: int,
) -> Iterator[PoseOutcome]:
    """One Ray task per batch of ``batch_size`` poses, retried when its worker dies.

    Without ``address`` Ray starts on this machine with ``workers`` CPUs; with one, it joins that
    cluster, whose nodes must have tslp and the same plugins installed.
    """
    try:
        import ray
    except ImportError:
        raise InputError("the Ray backend needs Ray: pip install 'tslp[ray]'") from None
    if address is not None:
        check_ray_address(address)
    started = not ray.is_initialized()
    if started:
        options = {"address": address} if address else {"num_cpus": workers}
        ray.init(**options, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1, max_retries=RAY_TASK_RETRIES)(run_poses)
        pending = [
            remote.remote(list(tasks[i:i + batch_size]), config, cache_dir) for i in range(0, len(tasks), batch_size)
        ]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield from ray.get(done[0])
    finally:
        if started:
            ray.shutdown()
