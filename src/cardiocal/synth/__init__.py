"""The digital phantom: truth models that write measured-looking data into ``data/raw/``.

No real recordings can be downloaded here, so every raw file the workflow reads is produced by a
documented *truth model* that is richer than the model the workflow fits. The truth settings live
in ``data/truth/truth.yaml`` (the answer key); the Snakemake workflow never reads ``data/truth/``.

Each stage registers one function
``synthesize(truth: dict, raw_dir: Path, seed: int, truth_run_dir: Path) -> list[Path]`` in
:data:`SYNTHESIZERS`; ``cardiocal synth`` runs them in order. Adding a stage is adding one entry.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

Synthesizer = Callable[[dict[str, Any], Path, int, Path], list[Path]]

#: stage name -> "module:function" (imported lazily so one stage's heavy imports do
#: not slow another)
SYNTHESIZERS: dict[str, str] = {
    "markers": "cardiocal.synth.markers:synthesize",
    "papillary": "cardiocal.synth.papillary:synthesize",
    "mri": "cardiocal.synth.phantom:synthesize",
    "tagged": "cardiocal.synth.tagged:synthesize",
    "pv": "cardiocal.synth.pv_loop:synthesize",
}


#: expensive stages, run only when named (``cardiocal synth --stage truth_run``): their outputs are
#: committed answer-key files that the cheap stages render into data/raw/
EXPENSIVE: dict[str, str] = {
    "truth_run": "cardiocal.synth.truth_run:synthesize",
}


def load(stage: str) -> Synthesizer:
    """Import the synthesizer registered for ``stage``."""
    module_name, function_name = {**SYNTHESIZERS, **EXPENSIVE}[stage].split(":")
    return getattr(importlib.import_module(module_name), function_name)
