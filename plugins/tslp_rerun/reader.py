"""Reading a tslp recording back offline, with rerun's own chunk reader (``rerun.chunk.RrdReader``).

The dataframe API needs the ``rerun-sdk[catalog]`` extra; the chunk reader does not. It yields
every chunk of the recording as an Arrow record batch, one entity each; here they are grouped by
entity and only the columns asked for are turned into Python values (a depth image's pixels never
are). A file without its footer (the experiment was killed) is read too, and marked unfinished.
"""

from __future__ import annotations

import json
import re
import warnings
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from tslp_core.errors import InputError
from tslp_rerun import paths
from tslp_rerun.blueprint import ArmSetLayout, layout_from_values
from tslp_rerun.recorder import APPLICATION_ID

_PROPERTIES = "__properties"
_ARM_SET = re.compile(r"arm_sets/(\d+)")
_WHISKERS = {"LineStrips3D:strips", "LineStrips2D:strips"}


@dataclass(frozen=True)
class Curve:
    """A learning curve: the mean evaluation score at each evaluation step."""

    steps: np.ndarray
    values: np.ndarray

    def as_dict(self) -> dict[str, list]:
        return {"steps": self.steps.tolist(), "values": self.values.tolist()}


@dataclass(frozen=True)
class ObjectInfo:
    """The placed object of one arm set."""

    name: str
    pose_index: int
    pose_probability: float
    mass: float
    n_vertices: int
    n_triangles: int


@dataclass(frozen=True)
class ArmSetInfo:
    """What the recording holds about one arm set.

    ``whiskers`` maps each whisker entity (relative to ``arm_sets/<i>``) to its number of strips
    (one per arm), ``marks`` each entity marking best arms to its number of strips;
    ``posterior_evaluations`` maps each policy to the number of steps its posterior was logged at
    (bars), ``posterior_whisker_steps`` to the number of steps its whisker colours were.
    """

    index: int
    n_arms: int
    mismatch: float | None
    grasp_kind: str
    object: ObjectInfo | None = None
    camera_pose: np.ndarray | None = None
    depth_shape: tuple[int, int] | None = None
    whiskers: dict[str, int] = field(default_factory=dict)
    marks: dict[str, int] = field(default_factory=dict)  # strips marking the best arms
    curves: dict[str, Curve] = field(default_factory=dict)
    posterior_evaluations: dict[str, int] = field(default_factory=dict)
    posterior_whisker_steps: dict[str, int] = field(default_factory=dict)
    scores: dict[str, dict[str, float]] = field(default_factory=dict)
    layout: ArmSetLayout | None = None  # how the blueprint framed its tab


@dataclass(frozen=True)
class RecordingSummary:
    """Everything ``tslp inspect`` reports about a recording.

    ``finished`` is False for a file whose experiment never reached its end (no summary); then
    ``scores`` and ``mismatch`` are empty and None. ``plugins`` maps plugin name to
    "distribution version"; ``curves`` are the policies' mean learning curves over all arm sets;
    ``entities`` maps every entity path (as rerun escapes it) to its component names.
    """

    path: str
    application_id: str
    recording_id: str
    name: str | None
    finished: bool
    experiment_id: str
    run_id: str
    command: str
    seed: int
    config: dict[str, Any]
    policies: tuple[str, ...]
    plugins: dict[str, str]
    versions: dict[str, str]
    scores: dict[str, dict[str, float]]
    mismatch: float | None
    arm_sets: list[ArmSetInfo]
    curves: dict[str, Curve]
    entities: dict[str, list[str]]

    def as_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (arrays as lists)."""
        out = asdict(self)
        out["policies"] = list(self.policies)
        out["curves"] = {name: curve.as_dict() for name, curve in self.curves.items()}
        out["arm_sets"] = [_arm_set_dict(s) for s in self.arm_sets]
        return out


def read_recording(path: str | Path) -> RecordingSummary:
    """Read a tslp .rrd file.

    :raises InputError: the file is missing, is not an .rrd file, or holds no tslp recording.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"no such recording file: {str(path)!r}")
    if path.is_dir():
        raise InputError(f"{str(path)!r} is a directory, not a recording file (.rrd)")
    from rerun.chunk import RrdReader

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no footer": a partial file, reported as unfinished
            reader = RrdReader(path)
            stores = reader.recordings()
            if not stores:
                raise InputError(f"{str(path)!r} holds no recording (only blueprints); is it a tslp recording?")
            store = stores[0]
            chunks = reader.stream(store=store).to_chunks()
    except (RuntimeError, ValueError, OSError) as exc:
        if isinstance(exc, InputError):
            raise
        reason = " ".join(str(exc).split())
        raise InputError(f"{str(path)!r} is not a readable rerun recording (.rrd): {reason}") from None
    if store.application_id != APPLICATION_ID:
        raise InputError(
            f"{str(path)!r} is a rerun recording of application {store.application_id!r}, not a tslp recording"
        )
    data = _Entities(chunks)
    return _summarise(path, store.application_id, store.recording_id, data)


class _Entities:
    """The recording's chunks grouped by entity path (without the leading slash)."""

    def __init__(self, chunks: list[Any]) -> None:
        self._batches: dict[str, list[tuple[bool, pa.RecordBatch]]] = defaultdict(list)
        for chunk in chunks:
            self._batches[chunk.entity_path.lstrip("/")].append((chunk.is_static, chunk.to_record_batch()))

    def paths(self) -> list[str]:
        return sorted(self._batches)

    def components(self, entity: str) -> list[str]:
        names: set[str] = set()
        for _, batch in self._batches.get(entity, []):
            for f in batch.schema:
                if (f.metadata or {}).get(b"rerun:kind") == b"data":
                    names.add(f.name)
        return sorted(names)

    def _last(self, entity: str, component: str) -> pa.Scalar | None:
        """The component's last value: static data wins, as it does in the viewer."""
        batches = sorted(self._batches.get(entity, []), key=lambda item: item[0])  # temporal first
        found = None
        for _, batch in batches:
            if component in batch.schema.names:
                column = batch.column(component)
                valid = np.flatnonzero(column.is_valid().to_numpy(zero_copy_only=False))
                if len(valid):
                    found = column[int(valid[-1])]
        return found

    def value(self, entity: str, component: str) -> Any:
        """The last value of a component as Python (a list: one element per instance)."""
        scalar = self._last(entity, component)
        return None if scalar is None else scalar.as_py()

    def one(self, entity: str, component: str) -> Any:
        """The single instance of a component, or None."""
        value = self.value(entity, component)
        return value[0] if value else None

    def count(self, entity: str, component: str) -> int:
        """The number of instances in a component's last value, without converting them."""
        scalar = self._last(entity, component)
        return 0 if scalar is None else len(scalar.values)

    def series(self, entity: str, component: str, timeline: str) -> tuple[np.ndarray, list[Any]]:
        """All rows of a component on a timeline, sorted by time."""
        times: list[np.ndarray] = []
        values: list[Any] = []
        for static, batch in self._batches.get(entity, []):
            if static or component not in batch.schema.names or timeline not in batch.schema.names:
                continue
            column = batch.column(component)
            valid = column.is_valid().to_numpy(zero_copy_only=False)
            times.append(batch.column(timeline).to_numpy(zero_copy_only=False)[valid])
            values.extend(v for v, ok in zip(column.to_pylist(), valid) if ok)
        if not times:
            return np.zeros(0, dtype=np.int64), []
        stamps = np.concatenate(times).astype(np.int64)
        order = np.argsort(stamps, kind="stable")
        return stamps[order], [values[i] for i in order]

    def rows(self, entity: str, component: str, timeline: str) -> int:
        """How many times a component was logged on a timeline, without converting its values."""
        return sum(
            len(batch.column(component)) - batch.column(component).null_count
            for static, batch in self._batches.get(entity, [])
            if not static and component in batch.schema.names and timeline in batch.schema.names
        )


def _curve(data: _Entities, entity: str) -> Curve | None:
    steps, values = data.series(entity, "Scalars:scalars", paths.STEP_TIMELINE)
    if not len(steps):
        return None
    return Curve(steps, np.array([v[0] for v in values], dtype=float))


def _properties(data: _Entities, name: str) -> dict[str, Any]:
    entity = f"{_PROPERTIES}/{name}"
    return {c: data.value(entity, c) for c in data.components(entity)}


def _summarise(path: Path, application_id: str, recording_id: str, data: _Entities) -> RecordingSummary:
    experiment = _properties(data, paths.PROPERTY_EXPERIMENT)
    if not experiment:
        raise InputError(f"{str(path)!r} is a rerun recording without tslp's experiment properties")
    plugins_prop = _properties(data, paths.PROPERTY_PLUGINS)
    plugins = dict(zip(plugins_prop.get("names") or [], plugins_prop.get("versions") or []))
    summary_prop = _properties(data, paths.PROPERTY_SUMMARY)
    summary = json.loads(summary_prop["json"][0]) if summary_prop.get("json") else None
    policies = tuple(experiment.get("policies") or ())
    arm_sets = [
        _arm_set(data, int(match.group(1)), policies)
        for match in (_ARM_SET.fullmatch(p) for p in data.paths())
        if match
    ]
    arm_sets.sort(key=lambda s: s.index)
    curves = {p: c for p in policies if (c := _curve(data, paths.mean_curve(p))) is not None}
    mismatch = None if summary is None else summary.get("prior_mismatch", {}).get("mean")
    return RecordingSummary(
        path=str(path),
        application_id=application_id,
        recording_id=recording_id,
        name=data.one(_PROPERTIES, "RecordingInfo:name"),
        finished=summary is not None,
        experiment_id=_first(experiment, "experiment_id", ""),
        run_id=_first(experiment, "run_id", ""),
        command=_first(experiment, "command", ""),
        seed=int(_first(experiment, "seed", -1)),
        config=json.loads(_first(experiment, "config", "{}")),
        policies=policies,
        plugins=plugins,
        versions={k: _first(experiment, k, "") for k in ("tslp_version", "rerun_sdk_version")},
        scores={} if summary is None else summary.get("policies", {}),
        mismatch=mismatch,
        arm_sets=arm_sets,
        curves=curves,
        entities={p: data.components(p) for p in data.paths() if not p.startswith(_PROPERTIES)},
    )


def _arm_set(data: _Entities, i: int, policies: tuple[str, ...]) -> ArmSetInfo:
    info = paths.arm_set(i)
    mismatch = data.one(info, "mismatch")
    obj = None
    mesh = paths.object_mesh(i)
    if data.components(mesh):
        obj = ObjectInfo(
            name=data.one(mesh, "name"),
            pose_index=int(data.one(mesh, "pose_index")),
            pose_probability=float(data.one(mesh, "pose_probability")),
            mass=float(data.one(mesh, "mass")),
            n_vertices=data.count(mesh, "Mesh3D:vertex_positions"),
            n_triangles=data.count(mesh, "Mesh3D:triangle_indices"),
        )
    camera_pose = None
    translation = data.one(paths.camera(i), "Transform3D:translation")
    rotation = data.one(paths.camera(i), "Transform3D:mat3x3")
    if translation is not None and rotation is not None:
        camera_pose = np.eye(4)
        camera_pose[:3, :3] = np.asarray(rotation, dtype=float).reshape(3, 3, order="F")  # rerun is column-major
        camera_pose[:3, 3] = translation
    image_format = data.one(paths.depth(i), "DepthImage:format")
    depth_shape = None if image_format is None else (int(image_format["height"]), int(image_format["width"]))
    prefix = info + "/"
    strips = {
        entity[len(prefix):]: data.count(entity, component)
        for entity in data.paths() if entity.startswith(prefix)
        for component in data.components(entity) if component in _WHISKERS
    }
    mark_prefixes = (paths.best_arms_2d(i)[len(prefix):], paths.posterior_best_2d(i, "")[len(prefix):])
    marks = {name: n for name, n in strips.items() if name.startswith(mark_prefixes)}
    whiskers = {name: n for name, n in strips.items() if name not in marks}
    curves = {p: c for p in policies if (c := _curve(data, paths.policy_curve(i, p))) is not None}
    posterior = {p: n for p in policies if (n := data.rows(paths.policy_posterior(i, p), "BarChart:values", paths.STEP_TIMELINE))}
    colour_steps = {}
    for p in policies:
        for entity, component in ((paths.posterior_arms_2d(i, p), "LineStrips2D:colors"),
                                  (paths.posterior_arms_3d(i, p), "LineStrips3D:colors")):
            if n := data.rows(entity, component, paths.STEP_TIMELINE):
                colour_steps[p] = n
    scores = {}
    for p in policies:
        entity = paths.policy(i, p)
        values = {c.removeprefix("score_"): data.one(entity, c) for c in data.components(entity) if c.startswith("score_")}
        if values:
            scores[p] = values
    return ArmSetInfo(
        index=i,
        n_arms=int(data.one(info, "n_arms") or 0),
        mismatch=None if mismatch is None or not np.isfinite(mismatch) else float(mismatch),
        grasp_kind=data.one(info, "grasp_kind") or "",
        object=obj,
        camera_pose=camera_pose,
        depth_shape=depth_shape,
        whiskers=whiskers,
        marks=marks,
        curves=curves,
        posterior_evaluations=posterior,
        posterior_whisker_steps=colour_steps,
        scores=scores,
        layout=_layout(data, i),
    )


def _layout(data: _Entities, i: int) -> ArmSetLayout | None:
    flags = data.value(paths.arm_set(i), "layout_flags")
    if flags is None:
        return None
    frame, eye = data.value(paths.arm_set(i), "layout_frame"), data.value(paths.arm_set(i), "layout_eye")
    return layout_from_values(i, flags, frame, eye)


def _first(values: dict[str, Any], key: str, default: Any) -> Any:
    value = values.get(key)
    return value[0] if value else default


def _arm_set_dict(info: ArmSetInfo) -> dict[str, Any]:
    out = asdict(info)
    out["camera_pose"] = None if info.camera_pose is None else info.camera_pose.tolist()
    out["depth_shape"] = None if info.depth_shape is None else list(info.depth_shape)
    out["curves"] = {name: curve.as_dict() for name, curve in info.curves.items()}
    return out
