"""A JSON result owned by one store: its layout version and its JSON schema, checked both ways."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cardiocal.io.atomic import Meta, write_json
from cardiocal.io.tables import read_json, schema_error


@dataclass(frozen=True)
class JsonStore:
    """``what`` (in words, for the writer's error), written with ``layout`` in its ``meta`` only
    if it meets ``schema``; read back checked for the layout, the finite numbers under the
    top-level keys ``finite`` and the schema, each failure one line naming the key."""

    what: str
    layout: str
    schema: Mapping[str, Any]
    finite: Sequence[str] = ()

    def write(self, path: str | Path, payload: Mapping[str, Any], meta: Meta) -> None:
        """Write atomically; a payload that breaks the schema is a defect of the stage that made
        it: ValueError, and nothing is written."""
        error = schema_error(payload, self.schema, None)
        if error is not None:
            raise ValueError(f"the {self.what} breaks its own schema: {error}")
        write_json(path, payload, meta, self.layout)

    def read(self, path: str | Path) -> dict[str, Any]:
        document = read_json(path, finite=self.finite, layout=self.layout)
        error = schema_error(document, self.schema, path)
        if error is not None:
            raise error
        return document
