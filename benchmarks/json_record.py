"""A benchmark's JSON record of finished runs: each run is added as it finishes (an interrupted
study keeps what it finished), replacing an earlier run of the same key."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Hashable
from pathlib import Path

from cardiocal.io import atomic_path


def add_to_record(path: Path, entry: dict, key: Callable[[dict], Hashable]) -> None:
    """Add ``entry`` to the JSON list at ``path`` (created if missing), dropping any entry with the
    same ``key``, atomically."""
    entries = json.loads(path.read_text()) if path.exists() else []
    entries = [e for e in entries if key(e) != key(entry)] + [entry]
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(entries, indent=1) + "\n")


def thread_settings() -> dict[str, str | None]:
    """The thread-count variables of this process, recorded beside a run's timings."""
    return {
        name: os.environ.get(name)
        for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
    }
