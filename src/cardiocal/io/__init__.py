"""Validating readers, atomic HDF5/JSON writers and provenance (``/meta``)."""

from cardiocal.io.atomic import (
    Meta,
    atomic_hdf5,
    atomic_path,
    config_hash,
    put_dataset,
    sha256_file,
    write_json,
)
from cardiocal.io.tables import (
    check_config,
    open_hdf5,
    read_attribute,
    read_csv_columns,
    read_dataset,
    read_json,
    read_yaml,
    require_file,
    require_finite,
    require_non_decreasing,
    schema_error,
)

__all__ = [
    "Meta",
    "atomic_hdf5",
    "atomic_path",
    "check_config",
    "config_hash",
    "open_hdf5",
    "put_dataset",
    "read_attribute",
    "read_csv_columns",
    "read_dataset",
    "read_json",
    "read_yaml",
    "require_file",
    "require_finite",
    "require_non_decreasing",
    "schema_error",
    "sha256_file",
    "write_json",
]
