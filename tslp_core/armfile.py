"""Arm files: K-armed problems given as arrays, for ``tslp bandit``.

An arm file is a ``.npz`` holding ``q`` (prior) and ``p`` (truth), both of shape (n_sets, K) with
values in [0, 1]; a 1-D pair is read as one arm set. It may also hold ``features``, (n_sets, K, F)
floats describing each arm's grasp (:mod:`tslp_core.features`), for policies that share what
they learn between similar arms.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from tslp_core.errors import InputError
from tslp_core.features import check_features
from tslp_core.types import ArmSet


MAX_VALUES = 10**8
"""Most values an array of an arm file may declare (800 MB as floats): a larger header is
refused before anything is read."""


def _declared_shape(data: np.lib.npyio.NpzFile, key: str, path: Path) -> tuple[int, ...]:
    """The shape an array's .npy header declares, read without reading the array."""
    with data.zip.open(f"{key}.npy") as member:
        try:
            version = np.lib.format.read_magic(member)
            read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
            shape, _, _ = read_header(member)
        except ValueError as exc:
            raise InputError(f"{path}: member {key!r} is not a numpy array ({exc})") from None
    return shape


def _real_array(data: np.lib.npyio.NpzFile, key: str, path: Path, holds: str) -> np.ndarray:
    """Member ``key`` as read, refused before reading when its header declares too many values,
    and after when it holds Python objects or no real numbers; ``holds`` says what it should."""
    shape = _declared_shape(data, key, path)
    if int(np.prod(shape, dtype=float)) > MAX_VALUES:
        raise InputError(f"{path}: array {key!r} declares shape {shape}, more than {MAX_VALUES:.0e} values; "
                         f"an arm file holds {holds}")
    try:
        array = data[key]
    except ValueError as exc:  # an object array would need pickle
        raise InputError(f"{path}: array {key!r} holds Python objects; save plain float arrays") from exc
    if not np.issubdtype(array.dtype, np.number) or np.issubdtype(array.dtype, np.complexfloating):
        raise InputError(f"{path}: array {key!r} has dtype {array.dtype}; save real numbers")
    return array


def _array(data: np.lib.npyio.NpzFile, key: str, path: Path) -> np.ndarray:
    if key not in data.files:
        found = ", ".join(data.files) or "nothing"
        raise InputError(f"{path}: arm file has no array {key!r} (found {found}); it needs 'q' (prior) and 'p' (truth)")
    array = np.atleast_2d(_real_array(data, key, path, "(n_sets, K) probabilities").astype(float))
    if array.ndim != 2 or array.shape[1] < 2:
        raise InputError(f"{path}: array {key!r} has shape {array.shape}; expected (n_sets, K) with K >= 2")
    bad = ~np.isfinite(array) | (array < 0) | (array > 1)
    if bad.any():
        s, k = np.argwhere(bad)[0]
        raise InputError(
            f"{path}: {key}[{s}, {k}] = {array[s, k]} is not a probability; "
            f"{int(bad.sum())} value(s) of {key!r} are NaN or outside [0, 1]"
        )
    return array


def load_arm_file(path: str | Path) -> list[ArmSet]:
    """Read and validate an arm file (never unpickles anything)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such arm file")
    with open(path, "rb") as handle:
        head = handle.read(6)
    if not head.startswith((b"PK\x03\x04", b"\x93NUMPY")):
        raise InputError(f"{path}: not an .npz arm file (it starts with neither a zip nor a numpy header); "
                         "save one with numpy.savez(path, q=..., p=...)")
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):  # a plain .npy: an array, no context manager
            raise InputError(f"{path}: expected an .npz archive with arrays 'q' and 'p', got a single array")
        with data:
            q, p = _array(data, "q", path), _array(data, "p", path)
            features = _features(data, path, q.shape)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{path}: not a readable .npz arm file ({type(exc).__name__}: {exc})") from exc
    if q.shape != p.shape:
        raise InputError(f"{path}: q has shape {q.shape} but p has shape {p.shape}; they must match")
    return [ArmSet(index=i, prior=q[i], truth=p[i], features=None if features is None else features[i])
            for i in range(len(q))]


def _features(data: np.lib.npyio.NpzFile, path: Path, shape: tuple[int, int]) -> np.ndarray | None:
    """The optional ``features`` array, checked against the arms' (n_sets, K)."""
    if "features" not in data.files:
        return None
    array = _real_array(data, "features", path, "(n_sets, K, F) grasp features")
    if array.ndim == 2 and shape[0] == 1:
        array = array[None]
    return check_features(array, shape, str(path))


def save_arm_file(path: str | Path, prior: np.ndarray, truth: np.ndarray) -> None:
    """Write arm sets as an arm file."""
    np.savez_compressed(path, q=np.asarray(prior, dtype=float), p=np.asarray(truth, dtype=float))
