"""Validating readers for the raw files a lab delivers (CSV tables, YAML sidecars).

Each reader checks what it reads (columns, numbers, NaNs, monotone time, shapes) and raises
:class:`cardiocal.InputError` with one line naming the file and the field.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import h5py
import jsonschema
import numpy as np
import yaml

from cardiocal.errors import InputError


def read_csv_columns(
    path: str | Path,
    numeric: Sequence[str],
    text: Sequence[str] = (),
    optional_numeric: Sequence[str] = (),
) -> dict[str, np.ndarray]:
    """Read a CSV with a header into column arrays.

    ``numeric`` columns must parse as finite floats in every row; ``optional_numeric`` columns may
    be empty (read as NaN) but never text; ``text`` columns are kept as strings. Extra columns are
    ignored; a row with more fields than the header is an error (a shifted row). The text is UTF-8,
    with or without a byte-order mark. Raises :class:`InputError` naming the file, the column and
    the first bad row.
    """
    path = Path(path)
    text_of_file = _utf8_text(path)
    reader = csv.DictReader(io.StringIO(text_of_file, newline=""), restkey=_SURPLUS)
    header = [name.strip() for name in (reader.fieldnames or [])]
    reader.fieldnames = header
    for name in (*numeric, *text, *optional_numeric):
        if name not in header:
            raise InputError(
                path, name, f"missing column (header has: {', '.join(header) or 'nothing'})"
            )
    rows = list(reader)
    if not rows:
        raise InputError(path, None, "no data rows")
    for index, row in enumerate(rows):
        if _SURPLUS in row:
            raise InputError(
                path,
                None,
                f"line {index + 2}: "
                f"{len(header) + len(row[_SURPLUS])} fields, the header has {len(header)}",
            )
    columns: dict[str, np.ndarray] = {}
    for name in text:
        columns[name] = np.array([(row[name] or "").strip() for row in rows], dtype=object)
    for name in (*numeric, *optional_numeric):
        required = name in numeric
        values = np.empty(len(rows))
        for index, row in enumerate(rows):
            cell = (row[name] or "").strip()
            line = index + 2  # 1-based, after the header
            if cell == "":
                if required:
                    raise InputError(path, name, f"empty value at line {line}")
                values[index] = np.nan
                continue
            try:
                values[index] = float(cell)
            except ValueError:
                raise InputError(path, name, f"not a number at line {line}: {cell!r}") from None
            if not np.isfinite(values[index]):
                raise InputError(path, name, f"non-finite value at line {line}: {cell!r}")
        columns[name] = values
    return columns


#: the key under which csv.DictReader keeps the fields of a row beyond the header's
_SURPLUS = "\0surplus"


def require_file(path: str | Path) -> Path:
    """``path`` if it is a file, else one line: a folder where a file is expected, or not found."""
    path = Path(path)
    if path.is_dir():
        raise InputError(path, None, "a folder, where a file is expected")
    if not path.is_file():
        raise InputError(path, None, "file not found")
    return path


def _wrong_layout(path: Path, found: Any, layout: str) -> InputError:
    return InputError(
        path,
        "meta.layout",
        f"{found!r}, expected {layout!r}: written by another version or another stage; "
        "rerun the rule that writes it",
    )


def open_hdf5(path: str | Path, layout: str | None = None) -> h5py.File:
    """``path`` opened for reading as HDF5, or one line: a folder, not found, not a readable HDF5
    file, or (if ``layout`` is given) a file whose ``/meta`` names another store or version of it
    (:func:`cardiocal.io.atomic_hdf5`)."""
    path = require_file(path)
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise InputError(
            path,
            None,
            "not a readable HDF5 file (truncated, or another format): "
            + str(error).splitlines()[0],
        ) from None
    if layout is not None:
        found = handle["meta"].attrs.get("layout") if "meta" in handle else None
        if found != layout:
            handle.close()
            raise _wrong_layout(path, found, layout)
    return handle


def read_attribute(path: Path, handle: h5py.Group, name: str) -> Any:
    """Attribute ``name`` of ``handle`` (a file or group of ``path``), or one line naming it
    (``group.name``) if it is missing."""
    if name not in handle.attrs:
        where = f"{handle.name.strip('/')}.{name}".strip("./")
        raise InputError(path, where, "missing attribute")
    return handle.attrs[name]


def read_dataset(
    path: Path,
    handle: h5py.Group,
    name: str,
    units: str,
    shape: Sequence[int] | None = None,
    finite: bool = True,
) -> np.ndarray:
    """Dataset ``name`` of ``handle`` (a file or group of ``path``), or one line naming it: missing,
    other units, another shape (``shape`` None: any; -1: any length on that axis) or (if
    ``finite``) a NaN or infinite value."""
    where = f"{handle.name.strip('/')}/{name}".strip("/")
    if name not in handle:
        raise InputError(path, where, "missing dataset")
    found = handle[name].attrs.get("units")
    if found != units:
        raise InputError(path, where, f"units {found!r}, expected {units!r}")
    data = handle[name][()]
    if shape is not None and (
        data.ndim != len(shape)
        or any(s not in (-1, d) for s, d in zip(shape, data.shape, strict=True))
    ):
        raise InputError(path, where, f"shape {data.shape}, expected {tuple(shape)}")
    if finite and np.issubdtype(data.dtype, np.floating) and not np.all(np.isfinite(data)):
        raise InputError(path, where, "contains NaN or infinite values")
    return data


def _utf8_text(path: Path) -> str:
    """The text of a file that must be UTF-8 (a byte-order mark is dropped), or one line
    saying why not."""
    data = require_file(path).read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise InputError(
            path,
            None,
            f"not UTF-8 text (byte {data[error.start]:#04x} at "
            f"offset {error.start}); save it as UTF-8",
        ) from None


def require_non_decreasing(
    path: str | Path,
    field: str,
    values: np.ndarray,
    strict: bool = False,
    first_line: int | np.integer = 2,
) -> None:
    """Raise :class:`InputError` unless ``values`` never decrease (``strict``: always increase);
    ``first_line``: the file's line of ``values[0]`` (2: the first row after a header)."""
    values = np.asarray(values, dtype=float)
    steps = np.diff(values)
    bad = np.flatnonzero(steps <= 0 if strict else steps < 0)
    if bad.size:
        i = int(bad[0])
        word = "increasing" if strict else "non-decreasing"
        raise InputError(
            path,
            field,
            f"not {word}: {values[i]:g} then {values[i + 1]:g} at "
            f"lines {first_line + i}-{first_line + i + 1}",
        )


def require_finite(document: Any, source: str | Path | None, where: str = "") -> None:
    """Raise :class:`InputError` naming the key of the first NaN or infinity in a loaded YAML or
    JSON document (``.nan``, ``.inf``): JSON-schema bounds never fail on NaN, so every number a
    reader or the config hands on is checked here first."""
    if isinstance(document, Mapping):
        for key, value in document.items():
            require_finite(value, source, f"{where}.{key}" if where else str(key))
    elif isinstance(document, list | tuple):
        for index, value in enumerate(document):
            require_finite(value, source, f"{where}[{index}]")
    elif isinstance(document, float) and not np.isfinite(document):
        raise InputError(source, where or "(top level)", f"not a finite number: {document}")


def schema_error(
    document: Any, schema: Mapping[str, Any], source: str | Path | None
) -> InputError | None:
    """The first violation of ``schema`` in ``document`` as a one-line :class:`InputError` naming
    the dotted key (None if it validates). A key the schema does not know (a misspelling: the
    schemas say ``additionalProperties: false``) is named with the closest known key."""
    import difflib

    errors = sorted(
        jsonschema.Draft202012Validator(schema).iter_errors(document),
        key=lambda e: (list(map(str, e.absolute_path)), e.validator),
    )
    if not errors:
        return None
    first = errors[0]
    where = ".".join(str(p) for p in first.absolute_path)
    if first.validator == "additionalProperties" and isinstance(first.instance, Mapping):
        known = list(first.schema.get("properties", {}))
        unknown = sorted(set(first.instance) - set(known))
        key = f"{where}.{unknown[0]}" if where else unknown[0]
        close = difflib.get_close_matches(unknown[0], known, n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"known keys: {', '.join(known)}"
        return InputError(source, key, f"unknown key ({hint})")
    return InputError(source, where or "(top level)", first.message)


def defining_file(key: str, files: Sequence[str | Path]) -> str:
    """The last of the config ``files`` (Snakemake merges them in order) whose YAML holds the
    dotted ``key`` or its longest prefix; all of them joined by " + " if none does."""
    parts = key.split(".") if key and key != "(top level)" else []
    best, depth = None, -1
    for file in files:
        try:
            node = yaml.safe_load(Path(file).read_text())
        except (OSError, yaml.YAMLError):
            continue
        found = 0
        for part in parts:
            if not isinstance(node, Mapping) or part not in node:
                break
            node, found = node[part], found + 1
        if found >= max(depth, 1 if parts else 0):
            best, depth = str(file), found
    return best if best is not None and depth > 0 else " + ".join(str(f) for f in files)


def check_config(
    config: Mapping[str, Any], schema_path: str | Path, files: Sequence[str | Path]
) -> None:
    """Raise the one-line :func:`schema_error` of a workflow config (before Snakemake's own
    validation, which prints the whole schema) and :func:`require_finite` of its numbers, naming
    the config file the offending key came from (:func:`defining_file`)."""
    try:
        require_finite(config, None)
        error = schema_error(config, yaml.safe_load(Path(schema_path).read_text()), None)
    except InputError as raised:
        error = raised
    if error is not None:
        raise InputError(defining_file(error.field or "", files), error.field, error.problem)


def read_json(path: str | Path, finite: Sequence[str] = (), layout: str | None = None) -> Any:
    """Read a JSON file (UTF-8) with one-line errors; the top-level entries ``finite`` must hold
    finite numbers only (:func:`require_finite`; a result may hold NaN elsewhere, e.g. a
    relaxation time never reached); if ``layout`` is given, ``meta.layout`` must name it (the
    store that owns the file, :func:`cardiocal.io.write_json`)."""
    path = Path(path)
    try:
        document = json.loads(_utf8_text(path))
    except json.JSONDecodeError as error:
        raise InputError(path, None, f"not valid JSON: {error}") from None
    if layout is not None:
        meta = document.get("meta") if isinstance(document, Mapping) else None
        found = meta.get("layout") if isinstance(meta, Mapping) else None
        if found != layout:
            raise _wrong_layout(path, found, layout)
    for key in finite:
        if not isinstance(document, Mapping) or key not in document:
            raise InputError(path, key, "missing")
        require_finite(document[key], path, key)
    return document


def read_yaml(path: str | Path, schema: Mapping[str, Any] | None = None) -> Any:
    """Read a YAML file and, if given, validate it against a JSON schema (one-line errors)."""
    path = Path(path)
    text = _utf8_text(path)
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise InputError(path, None, f"not valid YAML: {error}") from None
    require_finite(document, path)
    if schema is not None:
        error = schema_error(document, schema, path)  # type: ignore[misc]  # name reused after except
        if error is not None:
            raise error
    return document
