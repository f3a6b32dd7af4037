"""Atomic writers: a killed run never leaves a half-written result.

Every result is written to ``<name>.<pid>.<random>.tmp`` in the destination folder, closed, then
moved over the destination with :func:`os.replace` (atomic on POSIX within one file system). On
any exception the temporary file is removed and nothing appears at the destination. The
temporary name is unique, so two processes writing the same file (two benchmarks building one
cached mesh) each complete their own and the last rename wins, instead of one renaming the
other's half-written file away.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import secrets
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

import cardiocal


def sha256_file(path: str | Path, chunk_bytes: int = 1 << 20) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(chunk_bytes), b""):
            digest.update(chunk)
    return digest.hexdigest()


def config_hash(params: Any) -> str:
    """Stable SHA-256 (first 16 hex digits) of a JSON-serialisable parameter tree."""
    text = json.dumps(params, sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Meta:
    """Provenance stored with every result: ``/meta`` in HDF5, ``"meta"`` in JSON."""

    params: Mapping[str, Any] = field(default_factory=dict)
    inputs: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return {
            "package_version": cardiocal.__version__,
            "source_hash": cardiocal.source_hash(),
            "config_hash": config_hash(self.params),
            "params_json": json.dumps(self.params, sort_keys=True, default=_json_default),
            "input_sha256": {str(p): sha256_file(p) for p in self.inputs},
        }


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it over ``path`` only if the block succeeds."""
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f"{final.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def atomic_hdf5(
    path: str | Path, meta: Meta | None = None, layout: str | None = None
) -> Iterator[h5py.File]:
    """Open an HDF5 file for writing that appears at ``path`` only once it is complete.

    The ``/meta`` group holds the package version, the source hash, the config hash and the
    SHA-256 of every input file, and ``layout``: the name and version of the store that owns the
    file (``"<store>/<version>"``), which its reader checks (:func:`cardiocal.io.open_hdf5`).
    """
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as handle:
            meta_group = handle.create_group("meta")
            if layout is not None:
                meta_group.attrs["layout"] = layout
            for key, value in (meta or Meta()).as_dict().items():
                if isinstance(value, dict):
                    sub = meta_group.create_group(key)
                    for name, item in value.items():
                        sub.attrs[name] = item
                else:
                    meta_group.attrs[key] = value
            yield handle


def put_dataset(
    group: h5py.Group, name: str, data: Any, units: str, description: str = ""
) -> h5py.Dataset:
    """Write one dataset with its ``units`` attribute (use ``"1"`` for dimensionless)."""
    dataset = group.create_dataset(name, data=np.asarray(data))
    dataset.attrs["units"] = units
    if description:
        dataset.attrs["description"] = description
    return dataset


def write_json(
    path: str | Path,
    payload: Mapping[str, Any],
    meta: Meta | None = None,
    layout: str | None = None,
) -> None:
    """Write ``payload`` (plus a ``"meta"`` entry, with the owning store's ``layout`` if given) as
    indented JSON, atomically."""
    document = dict(payload)
    if meta is not None or layout is not None:
        document["meta"] = (meta or Meta()).as_dict() | ({"layout": layout} if layout else {})
    with atomic_path(path) as tmp:
        tmp.write_text(
            json.dumps(document, indent=2, sort_keys=False, default=_json_default) + "\n"
        )


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
