"""Logging for workflow scripts: everything a rule's script logs or prints to stderr goes to its log."""

from __future__ import annotations

import logging
import sys


def log_to(log_path: str) -> logging.Logger:
    """Send logging and stderr of this process to ``log_path``; return the ``cardiocal`` logger."""
    handle = open(log_path, "w", buffering=1)
    sys.stderr = handle
    logging.basicConfig(stream=handle, level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s", force=True)
    return logging.getLogger("cardiocal")
