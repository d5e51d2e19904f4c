"""``tslp benchmark``: the paper's Table I and Fig. 3 over a whole split of objects."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from tslp_core.benchmark import RECORDING, run
from tslp_core.benchmark.backends import BACKENDS
from tslp_core.cli.base import cli, component_options, protocol_options


class PoseCount(click.ParamType):
    """``N`` (an integer >= 1) or ``all``."""

    name = "N|all"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> int | None:
        if value is None or (isinstance(value, str) and value.strip().lower() == "all"):
            return None
        try:
            count = int(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is neither a number of poses nor 'all'", param, ctx)
        if count < 1:
            self.fail(f"{count} poses: ask for at least 1, or for all", param, ctx)
        return count


@cli.command(name="benchmark")
@click.option("--objects", default="random-urdfs:test", show_default=True,
              help="SOURCE:SPLIT, SOURCE, or comma-separated object ids (see `tslp objects`).")
@click.option("--out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Results folder: Parquet tables, reports, figures and the recording.")
@click.option("--poses", type=PoseCount(), default="all", show_default=True,
              help="How many stable poses to draw (reproducibly, from --seed) from the selection, or all.")
@component_options
@protocol_options
@click.option("--resume", is_flag=True, help="Finish the benchmark already in --out (same configuration).")
@click.option("--backend", type=click.Choice(BACKENDS), default="local", show_default=True,
              help="local: this machine's processes (--workers); ray: a Ray cluster, started here unless --ray-address.")
@click.option("--ray-address", default=None, help="HOST:PORT (or ray://HOST:PORT) of a running Ray cluster.")
@click.option("--cache", "cache_dir", type=click.Path(path_type=Path, file_okay=False), default=None,
              help="Folder of cached arm sets (default $TSLP_CACHE_DIR or ~/.cache/tslp/arms).")
@click.option("--no-cache", is_flag=True, help="Compute every arm set afresh and store none.")
@click.option("--no-record", is_flag=True, help=f"Write no rerun recording ({RECORDING}).")
def benchmark_command(objects: str, out: Path, poses: int | None, sensor: str, world: str, gripper: str, sampler: str, prior: str,
                      oracle: str, arms: int, arm_sets: int, policies: tuple[str, ...], runs: int, steps: int,
                      eval_every: int, eval_samples: int, seed: int, workers: int, as_json: bool,
                      plugin_options: dict[str, dict[str, Any]], resume: bool,
                      backend: str, ray_address: str | None, cache_dir: Path | None, no_cache: bool,
                      no_record: bool) -> None:
    """Run the paper's experiment on every stable pose of a selection of objects.

    Per pose: arm sets (grasps, prior q, truth p, cached across benchmarks), every policy's runs,
    and its results written at once to --out as Parquet parts (runs/, arm_sets/, poses/; see
    docs/benchmark.md for the schema). Interrupted, even killed, it finishes with --resume.
    Poses whose sampler finds too few arms, or whose arms all have p = 0, are skipped and listed;
    a pose on which a plugin fails is listed as failed, and the rest go on.

    Writes and prints Table I (table1.md, table1.csv: mean, std, 95 % CI over poses, change
    against greedy, gap to the oracle), and writes Fig. 3a and 3b, the mean learning curves and a
    rerun recording. Numbers do not depend on --workers or --backend.
    """
    results = run(
        objects, out=out, poses=poses, sensor=sensor, world=world, gripper=gripper, sampler=sampler, prior=prior, oracle=oracle,
        policies=policies, arms=arms, arm_sets=arm_sets, runs=runs, steps=steps, eval_every=eval_every,
        eval_samples=eval_samples, seed=seed, workers=workers, resume=resume, backend=backend,
        ray_address=ray_address, cache_dir=cache_dir, use_cache=not no_cache, record=not no_record,
        progress=not as_json, plugin_options=plugin_options,
    )
    if as_json:
        click.echo(json.dumps(results.report.to_dict(), indent=2, default=float))
        return
    click.echo(results.report.markdown())
    for skipped in results.skipped_objects:
        click.echo(f"object {skipped.object_id} not loaded: {skipped.reason}")
    click.echo("")
    click.echo(f"results: {results.folder}  ({', '.join(sorted(p.name for p in results.files.values()))})")
