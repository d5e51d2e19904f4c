"""``tslp inspect FILE.rrd``: what a recording holds, read offline."""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Sequence
from typing import TYPE_CHECKING

import click

from tslp_core.metrics import interval_text, number_text


if TYPE_CHECKING:
    from tslp_rerun.reader import ArmSetInfo, RecordingSummary


@click.command()
@click.argument("recording", type=click.Path(dir_okay=True))
@click.option("--json", "as_json", is_flag=True, help="Print everything as JSON.")
def inspect(recording: str, as_json: bool) -> None:
    """Show what a tslp recording (.rrd) holds: the experiment, its plugins and their versions,
    the object and camera, the policies' scores, the prior mismatch M and the entities.

    Open the file itself with the rerun viewer: rerun RECORDING.
    """
    from tslp_rerun.reader import read_recording

    summary = read_recording(recording)  # a TslpError becomes one line and exit 2 in `tslp`
    if as_json:
        click.echo(json.dumps(summary.as_dict(), indent=2))
    else:
        click.echo(format_summary(summary))


def format_summary(summary: RecordingSummary) -> str:
    """The human-readable report of :func:`inspect`."""
    lines = [
        f"recording   {summary.path} (application {summary.application_id}, recording {summary.recording_id})",
        "status      " + ("complete" if summary.finished else "unfinished: the experiment stopped before its summary"),
        f"experiment  {summary.experiment_id}: tslp {summary.command}, seed {summary.seed}, "
        f"tslp {summary.versions.get('tslp_version', '?')}, rerun-sdk {summary.versions.get('rerun_sdk_version', '?')}",
        f"config      {json.dumps(summary.config, sort_keys=True)}",
        "plugins     " + ", ".join(f"{name} ({version.strip() or 'unversioned'})" for name, version in summary.plugins.items()),
    ]
    sets = summary.arm_sets
    if sets:
        kinds = sorted({s.grasp_kind for s in sets if s.grasp_kind})
        lines.append(f"arm sets    {len(sets)} x K={sets[0].n_arms}" + (f", {', '.join(kinds)} grasps" if kinds else ", no geometry"))
    for line in _objects(sets):
        lines.append(f"object      {line}")
    for line in _cameras(sets):
        lines.append(f"camera      {line}")
    if summary.finished:
        mismatch = summary.mismatch
        lines.append("prior mismatch M: " + ("undefined (constant q or p)" if mismatch is None else f"{mismatch:.3f}")
                     + f" (mean over {len(sets)} arm sets)")
    lines.append("")
    width = max([len("policy"), *(len(p) for p in summary.policies)])
    lines.append(f"{'policy':<{width}}  {'score':>7}  {'std':>9}  {'95% CI':>17}  {'n':>5}  curve")
    for name in summary.policies:
        curve = summary.curves.get(name)
        points = f"{len(curve.steps)} evaluations" if curve is not None else "-"
        s = summary.scores.get(name)
        if s is None:
            lines.append(f"{name:<{width}}  {'-':>7}  {'-':>9}  {'-':>17}  {'-':>5}  {points}")
        else:
            lines.append(f"{name:<{width}}  {s['mean']:7.2f}  {number_text(s['std'], '6.2f'):>9}  "
                         f"{interval_text(s['ci_low'], s['ci_high'], '6.2f'):>17}  {s['n']:5d}  {points}")
    lines.append("")
    lines.extend(_entities(summary.entities))
    return "\n".join(lines)


def _objects(sets: Sequence[ArmSetInfo]) -> list[str]:
    groups: dict[tuple, list[int]] = defaultdict(list)
    for s in sets:
        if s.object is not None:
            o = s.object
            groups[(o.name, o.pose_index, o.pose_probability, o.mass, o.n_vertices, o.n_triangles)].append(s.index)
    return [
        f"{name}, stable pose {pose} (probability {prob:.3f}), mass {mass:.3f} kg, mesh {nv} vertices / {nt} triangles"
        + _sets_note(indices, len(sets))
        for (name, pose, prob, mass, nv, nt), indices in groups.items()
    ]


def _cameras(sets: Sequence[ArmSetInfo]) -> list[str]:
    groups: dict[tuple, list[int]] = defaultdict(list)
    for s in sets:
        if s.camera_pose is not None:
            key = (tuple(round(v, 4) for v in s.camera_pose[:3, 3]), s.depth_shape)
            groups[key].append(s.index)
    return [
        f"at ({x:.3f}, {y:.3f}, {z:.3f}) m, depth image {shape[1]}x{shape[0]}" + _sets_note(indices, len(sets))
        for ((x, y, z), shape), indices in groups.items()
    ]


def _sets_note(indices: list[int], n_sets: int) -> str:
    return "" if len(indices) == n_sets else f" (arm sets {', '.join(map(str, indices))})"


def _entities(entities: dict[str, list[str]]) -> list[str]:
    """Entities with the arm-set index folded into ``*``, so ten sets make one line each."""
    folded: dict[str, tuple[int, set[str]]] = {}
    for path, components in entities.items():
        parts = path.split("/")
        if len(parts) > 1 and parts[0] == "arm_sets" and parts[1].isdigit():
            parts[1] = "*"
        key = "/".join(parts)
        count, names = folded.get(key, (0, set()))
        folded[key] = (count + 1, names | set(components))
    lines = [f"entities    {len(entities)}" + (f" ({len(folded)} kinds, arm sets folded into *)" if len(folded) < len(entities) else "")]
    width = max(len(k) for k in folded) if folded else 0
    for key in sorted(folded):
        count, names = folded[key]
        lines.append(f"  {key:<{width}}  x{count:<3} {', '.join(sorted(names))}")
    return lines
