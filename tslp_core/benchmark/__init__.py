"""``tslp benchmark``: the paper's whole experiment over a split of objects, resumable, on one
machine or a Ray cluster.

Every stable pose of the selection (or N of them, drawn reproducibly) gets 10 arm sets, every
policy runs 10 times on each, and each finished pose is stored at once as Parquet parts in the
output folder (:mod:`.store`), so a killed run loses at most the poses in flight and
``--resume`` finishes the job. The report (Table I, Fig. 3a/3b, learning curves, a rerun
recording) is made from the stored tables, so it is the same however many times the run was
interrupted.

From Python::

    from tslp_core import benchmark

    results = benchmark.run("random-urdfs:test", out="bench", poses=20, workers=2)
    print(results.report.table_one_markdown())
    runs = results.runs.to_pandas()        # one row per (pose, arm set, policy, run)
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from tslp_core.arms import build_world
from tslp_core.benchmark.armcache import default_cache_dir
from tslp_core.benchmark.backends import BACKENDS, local_outcomes, ray_outcomes
from tslp_core.benchmark.config import BenchmarkConfig
from tslp_core.benchmark.plots import write_figures
from tslp_core.benchmark.pose import DONE, SKIPPED, PoseOutcome
from tslp_core.benchmark.report import BenchmarkReport, build_report
from tslp_core.benchmark.store import ResultStore, part_name
from tslp_core.components import resolve
from tslp_core.errors import InputError, check_count
from tslp_core.experiment import PAPER_POLICIES, check_experiment_memory, check_policies
from tslp_core.plugins import Registry, get_registry
from tslp_core.progress import progress_bar
from tslp_core.seeding import Stream, generator
from tslp_core.physics import DEFAULT_WORLD
from tslp_core.sensor import DEFAULT_SENSOR
from tslp_core.sweep import PoseTask, SkippedObject, pose_tasks
from tslp_core.types import ExperimentInfo

RECORDING = "benchmark.rrd"
REPORT_FILES = {"table_one_md": "table1.md", "table_one_csv": "table1.csv", "summary": "summary.json"}


@dataclass(frozen=True)
class BenchmarkResults:
    """A finished (or resumed-and-finished) benchmark: its folder, report and tables."""

    folder: Path
    report: BenchmarkReport
    skipped_objects: list[SkippedObject]
    files: dict[str, Path]

    @property
    def store(self) -> ResultStore:
        return ResultStore(self.folder)

    @property
    def runs(self) -> pa.Table:
        """One row per (pose, arm set, policy, run); ``.to_pandas()`` for a DataFrame."""
        return self.store.read("runs")

    @property
    def arm_sets(self) -> pa.Table:
        return self.store.read("arm_sets")

    @property
    def poses(self) -> pa.Table:
        return self.store.read("poses")


def run(
    objects: str = "random-urdfs:test",
    *,
    out: str | os.PathLike[str],
    poses: int | None = None,
    sensor: str = DEFAULT_SENSOR,
    world: str = DEFAULT_WORLD,
    gripper: str = "yumi",
    sampler: str = "antipodal",
    prior: str = "gqcnn",
    oracle: str = "wrench",
    policies: Sequence[str] = PAPER_POLICIES,
    arms: int = 100,
    arm_sets: int = 10,
    runs: int = 10,
    steps: int = 500,
    eval_every: int = 10,
    eval_samples: int = 100,
    seed: int = 0,
    workers: int = 1,
    resume: bool = False,
    backend: str = "local",
    ray_address: str | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    use_cache: bool = True,
    record: bool = True,
    progress: bool = False,
    registry: Registry | None = None,
    plugin_options: Mapping[str, Mapping[str, Any]] | None = None,
) -> BenchmarkResults:
    """Run (or, with ``resume``, finish) a benchmark into the folder ``out`` and report on it.

    Every check that can fail (names, parameters, the folder, the backend) runs before any pose.
    ``sensor`` and ``world`` choose the regime: the depth camera's model and the physics of the truth.
    ``cache_dir`` holds the arm sets (default :func:`~.armcache.default_cache_dir`).
    ``plugin_options`` reach the benchmark's event hooks as ``experiment.options``.
    """
    registry = registry or get_registry()
    options = registry.resolve_options(plugin_options)
    workers = check_count("workers", workers)
    if backend not in BACKENDS:
        raise InputError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if ray_address is not None and backend != "ray":
        raise InputError("--ray-address needs --backend ray")
    check_policies(policies, registry)
    references = {"gripper": gripper, "sampler": sampler, "prior": prior, "oracle": oracle}
    config = BenchmarkConfig(
        objects=objects, poses=poses, sensor=sensor, world=world, gripper=gripper, sampler=sampler, prior=prior, oracle=oracle,
        policies=tuple(policies), arms=arms, arm_sets=arm_sets, runs=runs, steps=steps, eval_every=eval_every,
        eval_samples=eval_samples, seed=seed, versions=component_versions(references, policies, registry),
    )
    build_world(gripper=gripper, sampler=sampler, prior=prior, oracle=config.oracle_reference, registry=registry)
    check_experiment_memory((arm_sets, arms), runs, config.protocol, len(policies), workers=workers, history=False)
    tasks, skipped_objects = select_poses(config, registry)
    store = ResultStore.open(out, config, resume=resume, n_poses=len(tasks))
    complete = store.completed()
    todo = [t for t in tasks if part_name(t) not in complete]
    cache = str(Path(cache_dir or default_cache_dir()).expanduser()) if use_cache else None
    if backend == "ray":
        batch = max(1, min(4, len(todo) // (4 * workers) or 1))
        outcomes = ray_outcomes(todo, config, cache, workers=workers, address=ray_address, batch_size=batch)
    else:
        outcomes = local_outcomes(todo, config, cache, workers=workers)

    recording = store.folder / RECORDING if record else None
    info = ExperimentInfo(
        experiment_id=config.digest(), command="benchmark", seed=config.seed,
        config={**config.to_dict(), "record": None if recording is None else str(recording)},
        plugins=registry.versions(), policies=config.policies, options=options,
    )
    registry.notify("tslp_benchmark_started", experiment=info, n_poses=len(tasks), n_todo=len(todo))
    _work_through(outcomes, store, config, info, registry, total=len(tasks), done=len(complete), progress=progress)

    report = build_report(config, store.read("runs"), store.read("poses"), len(tasks), store.read("arms"))
    files = write_reports(report, store.folder)
    registry.notify("tslp_benchmark_finished", experiment=info, report=report)
    if recording is not None and recording.exists():
        files["recording"] = recording
    return BenchmarkResults(store.folder, report, skipped_objects, files)


def component_versions(references: dict[str, str], policies: Sequence[str], registry: Registry) -> dict[str, str]:
    """``{"prior": "tslp 0.1.0", "policy tslp-5": "tslp 0.1.0", ...}``: the version of the
    plugin behind every component, so that upgrading one is a change of configuration."""
    versions = registry.versions()
    named = {**references, **{f"policy {p}": p for p in policies}}
    return {
        key: versions.get(resolve(key.partition(" ")[0], reference, registry)[0].plugin, "unknown")
        for key, reference in named.items()
    }


def select_poses(config: BenchmarkConfig, registry: Registry) -> tuple[list[PoseTask], list[SkippedObject]]:
    """Every stable pose of the selection, or ``config.poses`` of them drawn with the seed (kept in
    the selection's order)."""
    tasks, skipped = pose_tasks(config.objects, world=config.physics, registry=registry)
    if not tasks:
        reasons = "; ".join(f"{s.object_id}: {s.reason}" for s in skipped[:3])
        raise InputError(f"{config.objects!r} has no stable pose to benchmark" + (f" ({reasons})" if reasons else ""))
    if config.poses is not None:
        if config.poses > len(tasks):
            raise InputError(f"--poses {config.poses}: {config.objects} has only {len(tasks)} stable poses; "
                             "ask for fewer or for all")
        chosen = generator(config.seed, Stream.SELECTION).choice(len(tasks), config.poses, replace=False)
        tasks = [tasks[i] for i in np.sort(chosen)]
    names = [part_name(t) for t in tasks]
    if len(set(names)) != len(names):
        clash = sorted({n for n in names if names.count(n) > 1})[0]
        raise InputError(f"two poses of the selection would share the results part {clash}; rename one object")
    return tasks, skipped


def _work_through(outcomes, store: ResultStore, config: BenchmarkConfig, info: ExperimentInfo,
                  registry: Registry, *, total: int, done: int, progress: bool) -> None:
    """Store each outcome as it arrives, tell the plugins, and keep the progress bar current."""
    counts = {"skipped": 0, "failed": 0}
    with progress_bar(total, "poses", enabled=progress) as bar:
        bar.set_postfix(counts, refresh=False)  # shown from the start, so a 0 is seen as a 0
        bar.update(done)
        for outcome in outcomes:
            store.write(outcome, config)
            registry.notify("tslp_pose_finished", experiment=info, outcome=outcome)
            if outcome.status != DONE:
                counts["skipped" if outcome.status == SKIPPED else "failed"] += 1
                bar.set_postfix(counts, refresh=False)
            bar.update()


def write_reports(report: BenchmarkReport, folder: Path) -> dict[str, Path]:
    """Table I as Markdown and CSV, the summary as JSON, and the figures, into ``folder``."""
    files = {key: folder / name for key, name in REPORT_FILES.items()}
    files["table_one_md"].write_text(report.markdown() + "\n")
    files["table_one_csv"].write_text(report.table_one_csv())
    files["summary"].write_text(json.dumps(report.to_dict(), indent=2, default=_plain) + "\n")
    files.update(write_figures(report, folder))
    return files


def _plain(value: Any) -> Any:
    return value.tolist() if isinstance(value, np.ndarray) else float(value)


__all__ = ["BenchmarkConfig", "BenchmarkReport", "BenchmarkResults", "PoseOutcome", "run"]
