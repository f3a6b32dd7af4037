"""Never overwrite a file this program did not write: staged outputs and a manifest of hashes.

``cardiocal synth`` and ``cardiocal verify`` write into folders a user also edits (``data/raw`` is
where a user's own data go). Their outputs are produced in a staging folder first; a target that
exists and is not in the folder's manifest (``.cardiocal-written.json``: relative path -> SHA-256
of the bytes written), or whose bytes changed since, is a user's file, and the run stops with one
line naming it before anything is moved, unless ``force``. Then every staged file replaces its
target (``os.replace``: atomic on one file system) and the manifest is rewritten.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from cardiocal.errors import InputError
from cardiocal.io.atomic import atomic_path, sha256_file
from cardiocal.io.tables import read_json

MANIFEST = ".cardiocal-written.json"


def read_manifest(folder: Path) -> dict[str, str]:
    """Relative path -> SHA-256 of the files written into ``folder`` (empty if none were)."""
    path = folder / MANIFEST
    if not path.is_file():
        return {}
    document = read_json(path)
    if not isinstance(document, dict) or not all(isinstance(v, str) for v in document.values()):
        raise InputError(path, None, "expected a mapping of relative paths to SHA-256 hex digests")
    return document


def write_staged(
    folder: Path,
    produce: Callable[[Path], list[Path]],
    force: bool = False,
    command: str = "cardiocal",
) -> list[tuple[Path, str]]:
    """Run ``produce(staging)`` (it returns the files it wrote under ``staging``), check every
    target in ``folder`` against the manifest (module docstring) and move the files in; returns
    (target, "wrote" | "replaced" | "replaced a file it did not write") in the order produced."""
    folder.mkdir(parents=True, exist_ok=True)
    manifest = read_manifest(folder)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".staging-") as staging:
        staged = [Path(p) for p in produce(Path(staging))]
        planned = [(path, folder / path.relative_to(staging)) for path in staged]
        foreign = [
            target
            for _, target in planned
            if target.exists()
            and manifest.get(target.relative_to(folder).as_posix()) != _digest(target)
        ]
        if foreign and not force:
            more = f" (and {len(foreign) - 1} more)" if len(foreign) > 1 else ""
            raise InputError(
                foreign[0],
                None,
                f"not written by {command}, or edited since{more}; "
                "nothing was written (--force replaces it)",
            )
        done = []
        for path, target in planned:
            relative = target.relative_to(folder).as_posix()
            action = (
                "wrote"
                if not target.exists()
                else ("replaced a file it did not write" if target in foreign else "replaced")
            )
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, target)
            manifest[relative] = sha256_file(target)
            done.append((target, action))
    with atomic_path(folder / MANIFEST) as tmp:
        tmp.write_text(
            json.dumps(dict(sorted(manifest.items())), indent=2) + "\n", encoding="utf-8"
        )
    return done


def _digest(path: Path) -> str | None:
    return sha256_file(path) if path.is_file() else None
