"""The weights file: ``torch.save`` of a plain dict (tensors, ints, floats, strings) read back
with ``torch.load(weights_only=True)``, so that loading a file can never run pickled code.

Layout: ``{"format": "tslp-gqcnn", "version": 1, "architecture": ARCHITECTURE,
"crop_window": int, "crop_size": int, "state_dict": {name: tensor}, "metadata": {str: scalar},
"checksum": str}``; the state dict holds the normalisation statistics as buffers. ``checksum`` is
the SHA-256 of the tensors (names, dtypes, shapes and bytes), checked on load: flipped bytes
inside a tensor load without complaint otherwise, and give a quietly wrong prior.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

from tslp_core.errors import InputError
from tslp_gqcnn.crops import CropSpec
from tslp_gqcnn.network import ARCHITECTURE, GQCNN

FORMAT = "tslp-gqcnn"
VERSION = 1
TRAIN_HINT = "train one with `tslp prior train DATASET_DIR --out MODEL.pt`"


def tensor_checksum(state_dict: dict[str, torch.Tensor]) -> str:
    """SHA-256 of every tensor's name, dtype, shape and bytes, in name order."""
    digest = hashlib.sha256()
    for name in sorted(state_dict):
        tensor = state_dict[name].detach().cpu().contiguous()
        digest.update(f"{name}|{tensor.dtype}|{tuple(tensor.shape)}|".encode())
        digest.update(tensor.numpy().tobytes() if tensor.numel() else b"")
    return digest.hexdigest()


def save_model(model: GQCNN, path: str | os.PathLike[str], crop: CropSpec, metadata: dict[str, Any]) -> Path:
    """Write ``model`` with its crop geometry and scalar ``metadata``, atomically."""
    for key, value in metadata.items():
        if not isinstance(value, (int, float, str, bool)):
            raise TypeError(f"weights metadata {key!r} must be an int, float, str or bool, got {type(value).__name__}")
    if crop.size != model.crop_size:
        raise ValueError(f"crop size {crop.size} does not match the network's input size {model.crop_size}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "architecture": ARCHITECTURE,
        "crop_window": crop.window,
        "crop_size": crop.size,
        "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
        "metadata": dict(metadata),
    }
    payload["checksum"] = tensor_checksum(payload["state_dict"])
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def load_model(path: str | os.PathLike[str]) -> tuple[GQCNN, CropSpec, dict[str, Any]]:
    """The network (in eval mode), its crop geometry and its metadata, from a weights file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"GQ-CNN weights file {str(path)!r} does not exist: {TRAIN_HINT}")
    with open(path, "rb") as handle:
        head = handle.read(2)
    if head != b"PK" and not head.startswith(b"\x80"):  # torch's zip format, or a legacy pickle
        raise InputError(f"GQ-CNN weights file {str(path)!r} is not a torch weights file "
                         f"(neither a zip archive nor a pickle): {TRAIN_HINT}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        if "weights only load failed" in str(exc).lower():
            raise InputError(
                f"GQ-CNN weights file {str(path)!r} holds pickled Python objects, which are refused "
                f"(loaded with weights_only=True): save a plain state dict instead, or {TRAIN_HINT}"
            ) from None
        raise InputError(f"GQ-CNN weights file {str(path)!r} is not a torch weights file: {TRAIN_HINT}") from None
    except (RuntimeError, EOFError, OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        first = str(exc).strip().splitlines()[0][:150] if str(exc).strip() else "empty file"
        reason = f"{type(exc).__name__}: {first}"
        raise InputError(f"GQ-CNN weights file {str(path)!r} is corrupt or truncated ({reason}): {TRAIN_HINT}") from None
    return _build(path, payload)


def _build(path: Path, payload: Any) -> tuple[GQCNN, CropSpec, dict[str, Any]]:
    where = f"GQ-CNN weights file {str(path)!r}"
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise InputError(f"{where} is a torch file but not a tslp GQ-CNN (no format {FORMAT!r}): {TRAIN_HINT}")
    if payload.get("version") != VERSION or payload.get("architecture") != ARCHITECTURE:
        raise InputError(
            f"{where} has architecture {payload.get('architecture')!r} version {payload.get('version')!r}, "
            f"this tslp reads {ARCHITECTURE!r} version {VERSION}: retrain it with this tslp ({TRAIN_HINT})"
        )
    state = payload.get("state_dict")
    if not isinstance(payload.get("checksum"), str):
        raise InputError(f"{where} has no checksum of its tensors, so corruption cannot be ruled out: {TRAIN_HINT}")
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise InputError(f"{where} holds no state dict of tensors: {TRAIN_HINT}")
    if tensor_checksum(state) != payload["checksum"]:
        raise InputError(f"{where} is corrupt: its tensors do not match the checksum stored with them; "
                         f"reinstall tslp for the shipped weights, or {TRAIN_HINT}")
    try:
        crop = CropSpec(window=int(payload["crop_window"]), size=int(payload["crop_size"]))
        model = GQCNN(crop_size=crop.size)
        model.load_state_dict(payload["state_dict"], strict=True)
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        reason = " ".join(str(exc).split())[:300]
        raise InputError(f"{where} does not match the GQ-CNN architecture ({reason}): {TRAIN_HINT}") from None
    model.eval()
    metadata = payload.get("metadata", {})
    return model, crop, dict(metadata) if isinstance(metadata, dict) else {}

