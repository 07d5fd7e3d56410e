"""Checkpoints: the whole state of a run in one ``.npz``, written atomically."""

import json
import os
from pathlib import Path

import numpy as np

__all__ = ["save_checkpoint", "load_checkpoint", "CheckpointError"]


from ..errors import CheckpointError  # noqa: E402 (re-exported)


def save_checkpoint(path, state, meta):
    """Write ``state`` (arrays and numbers) and ``meta`` (JSON-able) to ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.npz")
    with open(tmp, "wb") as fh:
        np.savez(fh, _meta=np.array(json.dumps(meta)), **state)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def load_checkpoint(path):
    """Return ``(state, meta)`` from a checkpoint written by :func:`save_checkpoint`."""
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["_meta"]))
            state = {k: data[k] for k in data.files if k != "_meta"}
    except (OSError, ValueError, KeyError) as exc:
        raise CheckpointError(f"checkpoint {path}: unreadable ({exc})") from None
    for k in ("t", "steps"):
        state[k] = state[k].item()
    return state, meta
