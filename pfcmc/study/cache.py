"""Stage cache and atomic files.

A stage result is stored as one ``.npz`` file
``<root>/<stage>/<key>.npz``: its arrays plus a ``__meta__`` entry holding
JSON (scalars, the wall time it took to compute). Files are written to a
temporary name in the same folder and moved in place with :func:`os.replace`
(atomic on POSIX), so a killed run never leaves a half-written entry, and two
workers writing the same key write the same bytes.
"""
from __future__ import annotations

import io
import json
import logging
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

META = "__meta__"


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if np.isfinite(f) else repr(f)  # 'nan', 'inf' as strings
    return obj


def _unjson(obj):
    if isinstance(obj, dict):
        return {k: _unjson(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_unjson(v) for v in obj]
    if obj in ("nan", "inf", "-inf"):
        return float(obj)
    return obj


def atomic_write_bytes(path: Path, data: bytes, fsync: bool = True) -> None:
    """Write ``data`` to ``path`` atomically (temp file in the same folder + os.replace).

    ``fsync`` also makes it durable against power loss (a killed process needs
    only the os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o644)  # mkstemp makes 0600; results are meant to be shared
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def pack(arrays: dict, meta: dict) -> bytes:
    """npz bytes of ``arrays`` plus the JSON ``meta``."""
    buf = io.BytesIO()
    arrs = {k: np.asarray(v) for k, v in arrays.items()}
    for k, v in arrs.items():
        if v.dtype == object:
            raise TypeError(f"array {k!r} has object dtype; store strings in meta")
    np.savez(buf, **arrs, **{META: np.array(json.dumps(_jsonable(meta), sort_keys=True))})
    return buf.getvalue()


def unpack(path: Path, meta_only: bool = False) -> tuple[dict, dict]:
    """Inverse of :func:`pack` for a file: ``(arrays, meta)``."""
    with np.load(path, allow_pickle=False) as z:
        meta = _unjson(json.loads(str(z[META])))
        arrays = {} if meta_only else {k: z[k] for k in z.files if k != META}
    return arrays, meta


class StageCache:
    """Cache of stage results under ``root`` (``None``: no caching)."""

    def __init__(self, root):
        self.root = None if root is None else Path(root)

    def path(self, stage: str, key: str) -> Path:
        return self.root / stage / f"{key}.npz"

    def load(self, stage: str, key: str, meta_only: bool = False):
        """``(arrays, meta)`` or None when absent or unreadable."""
        if self.root is None:
            return None
        p = self.path(stage, key)
        if not p.exists():
            return None
        try:
            return unpack(p, meta_only=meta_only)
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
            log.warning("ignoring unreadable cache entry %s (%s)", p, exc)
            return None

    def save(self, stage: str, key: str, arrays: dict, meta: dict) -> None:
        if self.root is None:
            return
        try:
            atomic_write_bytes(self.path(stage, key), pack(arrays, meta), fsync=False)
        except OSError as exc:  # a read-only or full disk must not fail the sample
            log.warning("could not write cache entry %s/%s (%s)", stage, key, exc)
