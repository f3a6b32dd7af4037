"""Logging for workflow scripts: everything a rule's script logs or prints to stderr
goes to its log.

A :class:`~cardiocal.errors.CardiocalError` that ends the script (bad input, a solver that did not
converge) prints its one line, ``cardiocal: <file>: <field>: <problem>``, to the console as well as
to the log, without a traceback: Snakemake's own report of the failed rule follows it. Any other
error keeps its traceback in the log and puts one line naming it and the log on the console.
"""

from __future__ import annotations

import logging
import sys
import traceback
from types import TracebackType

from cardiocal.errors import CardiocalError


def log_to(log_path: str) -> logging.Logger:
    """Send logging and stderr of this process to ``log_path``; return the ``cardiocal`` logger."""
    console = sys.stderr
    handle = open(log_path, "w", buffering=1)
    sys.stderr = handle
    logging.basicConfig(
        stream=handle,
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(message)s",
        force=True,
    )

    def report(
        kind: type[BaseException], error: BaseException, trace: TracebackType | None
    ) -> None:
        if issubclass(kind, CardiocalError):
            line = f"cardiocal: {error}"
        else:
            traceback.print_exception(kind, error, trace, file=handle)
            line = (
                f"cardiocal: unexpected {kind.__name__}: "
                f"{' '.join(str(error).split())} (traceback in {log_path})"
            )
        for stream in (handle, console):
            print(line, file=stream, flush=True)

    sys.excepthook = report
    return logging.getLogger("cardiocal")
