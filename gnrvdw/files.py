"""Files written whole or not at all: a temporary file beside the target, then one rename; and values made fit
for JSON.  Imports nothing of gnrvdw.

A reader never sees a half-written file, and a kill mid-write leaves the previous version in place.
"""

from __future__ import annotations

import errno
import json
import math
import os
from pathlib import Path

import numpy as np

#: OSError numbers of a device that takes no more (a full disk, a quota, a file too large, an I/O error): a run
#: that meets one fails (the CLI's exit 1) and keeps its finished steps; other OSErrors name a path that is wrong
DEVICE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO})


def _temporary(path: Path) -> Path:
    # hidden, and unique per process, so two writers of one target never share a temporary file
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def remove_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Remove the temporary files that writers killed mid-write left in ``folder`` and below (the caller knows no
    writer of that folder is alive, as a resumed run does of its staging folder); returns what was removed."""
    stale = sorted(Path(folder).rglob(".*.*.tmp"))
    for path in stale:
        path.unlink(missing_ok=True)
    return stale


def atomic_write_bytes(path: str | os.PathLike, data: bytes, durable: bool = True) -> None:
    """Write ``data`` to ``path`` atomically; ``durable`` also fsyncs it, so it survives a power cut."""
    path = Path(path)
    tmp = _temporary(path)
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | os.PathLike, text: str, durable: bool = True) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode(), durable)


def atomic_write_json(path: str | os.PathLike, obj, durable: bool = True) -> None:
    """Write ``obj`` as indented JSON (keys in their order, NaN refused) to ``path`` atomically."""
    atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n", durable)


def atomic_savefig(fig, path: str | os.PathLike, **savefig_kwargs) -> None:
    """Save a matplotlib figure to ``path`` atomically (the format from the suffix unless given)."""
    path = Path(path)
    tmp = _temporary(path)
    savefig_kwargs.setdefault("format", path.suffix.lstrip(".") or "png")
    try:
        fig.savefig(tmp, **savefig_kwargs)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def json_safe(obj):
    """``obj`` as JSON can hold it: numpy arrays and scalars as Python lists and numbers, NaN and inf as None, keys
    as strings."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj
