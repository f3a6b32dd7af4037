"""Bad papillary inputs give one-line errors naming the file and the field."""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.errors import InputError
from cardiocal.reduced import Fiber, Protocol, simulate_twitches

from .conftest import write_twitches


@pytest.fixture()
def twitch_rows(law):
    sim = simulate_twitches(
        law,
        Fiber(5e-3, 1.3e-3, 1, 1000.0),
        Protocol(np.array([0.01, 0.01]), np.array([np.inf, 0.08]), 0.3, 1e-3),
    )
    rng = np.random.default_rng(0)
    noisy = lambda x, sd: x + rng.normal(0, sd, x.size)  # noqa: E731
    return [
        (
            10.0,
            None,
            sim.time_s,
            noisy(sim.length_m[0] * 1e3, 0.002),
            noisy(sim.force_n[0] * 1e3, 0.3),
        ),
        (
            10.0,
            80.0,
            sim.time_s,
            noisy(sim.length_m[1] * 1e3, 0.002),
            noisy(sim.force_n[1] * 1e3, 0.3),
        ),
    ]


def one_line(error: InputError, *words: str) -> None:
    message = str(error)
    assert "\n" not in message
    for word in words:
        assert word in message, message


def test_good_files_are_read(tmp_path, twitch_rows):
    data = read_papillary(*write_twitches(tmp_path, twitch_rows))
    assert (
        len(data.twitches) == 2
        and data.twitches[0].isometric
        and np.isclose(data.twitches[1].afterload_n, 0.08)
    )


def test_afterload_below_the_peak_without_isotonic_phase(tmp_path, twitch_rows):
    """An isometric recording labelled with an afterload below its peak force."""
    preload, _, t, length, force = twitch_rows[0]
    csv_path, yaml_path = write_twitches(tmp_path, [(preload, 60.0, t, length, force)])
    with pytest.raises(InputError) as error:
        read_papillary(csv_path, yaml_path)
    one_line(error.value, "twitches.csv", "afterload_mn", "no isotonic phase")


def test_non_monotone_time(tmp_path, twitch_rows):
    preload, after, t, length, force = twitch_rows[1]
    t = t.copy()
    t[[50, 51]] = t[[51, 50]]
    with pytest.raises(InputError) as error:
        read_papillary(
            *write_twitches(tmp_path, [twitch_rows[0], (preload, after, t, length, force)])
        )
    one_line(error.value, "twitches.csv", "time_s", "increasing")


def test_negative_radius(tmp_path, twitch_rows):
    with pytest.raises(InputError) as error:
        read_papillary(*write_twitches(tmp_path, twitch_rows, radius_mm=-1.3))
    one_line(error.value, "specimen.yaml", "radius_mm")


def test_missing_specimen_file(tmp_path, twitch_rows):
    csv_path, yaml_path = write_twitches(tmp_path, twitch_rows)
    yaml_path.unlink()
    with pytest.raises(InputError) as error:
        read_papillary(csv_path, yaml_path)
    one_line(error.value, "specimen.yaml", "file not found")


@pytest.mark.parametrize(
    ("mistake", "file", "field"),
    [
        ("forces in N", "twitches.csv", "force_mn"),
        ("lengths in m", "twitches.csv", "length_mm"),
        ("radius in cm", "specimen.yaml", "radius_mm"),
    ],
)
def test_a_unit_mistake_is_refused_from_the_physics(tmp_path, twitch_rows, mistake, file, field):
    """Written in the wrong unit, a recording contradicts its own protocol: the lever holds the
    preload before the stimulus (forces in N), the rest length is at least the unloaded one (lengths
    in m), and the developed stress is one a cardiac muscle develops (a radius in cm)."""
    rows, radius_mm = twitch_rows, 1.3
    if mistake == "forces in N":
        rows = [(p, a, t, length, force * 1e-3) for p, a, t, length, force in rows]
    elif mistake == "lengths in m":
        rows = [(p, a, t, length * 1e-3, force) for p, a, t, length, force in rows]
    else:
        radius_mm = 0.13
    with pytest.raises(InputError) as error:
        read_papillary(*write_twitches(tmp_path, rows, radius_mm=radius_mm))
    one_line(error.value, file, field, "unit")


@pytest.mark.parametrize(
    ("edit", "key", "message"),
    [
        (
            lambda c: c["fiber"]["calibration"]["joint"].append("crossbridge.k00_pa"),
            "fiber.calibration.joint",
            "'crossbridge.k00_pa' is not a parameter of the fibre law",
        ),
        (
            lambda c: c["fiber"]["calibration"]["bounds"].pop("activation.duration_s"),
            "fiber.calibration.bounds",
            "no bounds for 'activation.duration_s'",
        ),
        (
            lambda c: c["fiber"]["calibration"]["bounds"].update(
                {"crossbridge.k0_pa": [1.0e6, 1.0e3]}
            ),
            "fiber.calibration.bounds.crossbridge.k0_pa",
            "must be increasing",
        ),
        (
            lambda c: c["discrepancy_fiber"]["base_parameters"].update(
                {"activation.onset": [0.0, 0.05]}
            ),
            "discrepancy_fiber.base_parameters",
            "'activation.onset' is not a parameter",
        ),
    ],
)
def test_calibration_settings_are_checked_before_any_fit(config, edit, key, message):
    """A bad parameter name or bound of the calibration (or of the fibre discrepancy's base
    parameters) is refused by the settings check that runs before any fit, naming the key."""
    import copy

    from cardiocal.calibrate.fiber import check_fiber_settings

    changed = copy.deepcopy(config)
    edit(changed)
    with pytest.raises(InputError) as error:
        check_fiber_settings(changed, "config/config.yaml")
    assert str(error.value).startswith(f"config/config.yaml: {key}: ") and message in str(
        error.value
    ), str(error.value)
