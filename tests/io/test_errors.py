"""Project errors survive the trip through a process pool (the phantom discrepancy's FE workers,
the benchmarks' variant pools) with their one-line message intact."""

from __future__ import annotations

import pickle
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from cardiocal.errors import ConvergenceError, InputError


def _raise_input_error() -> None:
    raise InputError(Path("data/raw/markers/case_A.csv"), "x_px", "not a number: 'abc'")


def test_an_input_error_pickles_to_the_same_line():
    error = InputError("results/mesh/phantom.h5", "/mesh/nodes_mm", "missing")
    again = pickle.loads(pickle.dumps(error))
    assert (
        type(again) is InputError
        and str(again) == str(error) == "results/mesh/phantom.h5: /mesh/nodes_mm: missing"
    )
    assert (again.path, again.field, again.problem) == (error.path, error.field, error.problem)
    assert str(pickle.loads(pickle.dumps(InputError(None, None, "no file")))) == "no file"
    assert (
        str(pickle.loads(pickle.dumps(ConvergenceError("load step 7: no convergence"))))
        == "load step 7: no convergence"
    )


def test_an_input_error_raised_in_a_worker_reaches_the_caller_as_itself():
    with ProcessPoolExecutor(max_workers=1) as pool:
        with pytest.raises(
            InputError, match=r"^data/raw/markers/case_A.csv: x_px: not a number: 'abc'$"
        ):
            pool.submit(_raise_input_error).result()
