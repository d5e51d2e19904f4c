"""A content-addressed store of arm sets, so that a pose's grasps, p and q are computed once.

Two entries per pose: the *arms* (the grasps of every set and their truth p), keyed by everything
that decides them, and the *prior* (q of those grasps), keyed by the arms' key plus the prior's
reference and version. Adding a policy or more runs reuses both; a changed prior recomputes only
q. Entries are .npz files of plain arrays (never pickles), written under a temporary name and
renamed, so a killed writer leaves no half entry and two processes can write the same entry.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from tslp_core.arms import SampledArms
from tslp_core.types import FloatArray, Grasps

CACHE_ENV = "TSLP_CACHE_DIR"
FORMAT = 1  # bump when the layout of an entry changes


def default_cache_dir() -> Path:
    """``$TSLP_CACHE_DIR``, else ``$XDG_CACHE_HOME/tslp/arms``, else ``~/.cache/tslp/arms``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "tslp" / "arms"


def entry_key(**parts: Any) -> str:
    """The hex digest of a JSON document of ``parts`` (arrays are hashed by their bytes)."""
    def plain(value: Any) -> Any:
        if isinstance(value, np.ndarray):
            return hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest() + str(value.shape)
        return value

    document = json.dumps({"format": FORMAT, **{k: plain(v) for k, v in parts.items()}}, sort_keys=True, default=str)
    return hashlib.sha256(document.encode()).hexdigest()


class ArmCache:
    """Entries under ``folder/<key[:2]>/<key>.npz``."""

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)

    def _path(self, key: str) -> Path:
        return self.folder / key[:2] / f"{key}.npz"

    def load_arms(self, key: str) -> list[SampledArms] | None:
        """The cached arm sets, or None when absent or unreadable (then they are recomputed)."""
        data = self._read(key)
        if data is None:
            return None
        n_sets = int(data["n_sets"])
        return [
            SampledArms(i, _unpack_grasps(data, f"set{i}."), data[f"set{i}.truth"]) for i in range(n_sets)
        ]

    def save_arms(self, key: str, sets: list[SampledArms]) -> None:
        arrays: dict[str, np.ndarray] = {"n_sets": np.array(len(sets))}
        for s in sets:
            arrays.update(_pack_grasps(s.grasps, f"set{s.index}."))
            arrays[f"set{s.index}.truth"] = s.truth
        self._write(key, arrays)

    def load_prior(self, key: str) -> list[FloatArray] | None:
        data = self._read(key)
        return None if data is None else list(data["prior"])

    def save_prior(self, key: str, priors: list[FloatArray]) -> None:
        self._write(key, {"prior": np.stack(priors)})

    def _read(self, key: str) -> dict[str, np.ndarray] | None:
        path = self._path(key)
        try:
            with np.load(path, allow_pickle=False) as data:
                return {name: data[name] for name in data.files}
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
            return None

    def _write(self, key: str, arrays: dict[str, np.ndarray]) -> None:
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        with open(temporary, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(temporary, path)


def _pack_grasps(grasps: Grasps, prefix: str) -> dict[str, np.ndarray]:
    """A grasp batch (a dataclass of arrays, possibly nested) as flat named arrays."""
    cls = type(grasps)
    arrays = {f"{prefix}class": np.array(f"{cls.__module__}:{cls.__qualname__}")}
    for spec in dataclasses.fields(grasps):
        if not spec.init:
            continue
        value = getattr(grasps, spec.name)
        if dataclasses.is_dataclass(value):
            arrays.update(_pack_grasps(value, f"{prefix}{spec.name}."))
        elif value is not None:
            arrays[f"{prefix}{spec.name}"] = np.asarray(value)
    return arrays


def _unpack_grasps(data: dict[str, np.ndarray], prefix: str) -> Any:
    module, _, name = str(data[f"{prefix}class"]).partition(":")
    cls = getattr(importlib.import_module(module), name)
    values = {}
    for spec in dataclasses.fields(cls):
        if not spec.init:
            continue
        key = f"{prefix}{spec.name}"
        if f"{key}.class" in data:
            values[spec.name] = _unpack_grasps(data, f"{key}.")
        elif key in data:
            values[spec.name] = data[key]
    return cls(**values)
