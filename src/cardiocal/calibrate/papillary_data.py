"""Reader of the papillary-muscle twitch recordings (format: data/raw/README.md, section papillary).

``twitches.csv``: columns ``preload_mn, afterload_mn, time_s, length_mm, force_mn``; one twitch is
the block of consecutive rows with the same (preload, afterload) pair; ``afterload_mn`` is empty
for a fully isometric twitch. ``specimen.yaml``: ``length_mm`` (unloaded), ``radius_mm``,
``temperature_c``. Every check raises a one-line :class:`~cardiocal.errors.InputError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cardiocal.errors import InputError
from cardiocal.io import read_csv_columns, read_yaml, require_non_decreasing

SPECIMEN_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "length_mm": {"type": "number", "exclusiveMinimum": 0},
        "radius_mm": {"type": "number", "exclusiveMinimum": 0},
        "temperature_c": {"type": "number"},
    },
    "required": ["length_mm", "radius_mm", "temperature_c"],
}

#: plausibility of a recording (a unit mistake shows as a factor of 10-1000): before the stimulus
#: the lever holds the preload, to this share of it (plus 8 force-noise SDs)
_REST_FORCE_SHARE = 0.2
#: the rest length under a tensile preload is at least the unloaded length (less this share) and
#: less than this multiple of it (cardiac muscle tears well before twice its slack length)
_REST_STRETCH = (0.98, 2.0)
#: the peak developed stress (peak force - preload) / (pi R0^2), kPa: cardiac muscle develops some
#: 10-100 kPa in a twitch (isolated papillary muscle), never above about 300 kPa
_DEVELOPED_STRESS_KPA = (0.1, 1000.0)
#: the calibration differentiates traces with a 21-sample Savitzky-Golay filter
_MIN_SAMPLES = 25
#: a twitch "shortens" if its length drops below L_p by this many length-noise SDs
_SHORTENING_SDS = 8.0


@dataclass(frozen=True)
class Twitch:
    """One recorded twitch in SI units; ``afterload_n`` is ``inf`` for a fully isometric twitch."""

    preload_n: float
    afterload_n: float
    time_s: np.ndarray
    length_m: np.ndarray
    force_n: np.ndarray

    @property
    def isometric(self) -> bool:
        return not np.isfinite(self.afterload_n)

    @property
    def label(self) -> str:
        after = "isometric" if self.isometric else f"afterload {self.afterload_n * 1e3:g} mN"
        return f"preload {self.preload_n * 1e3:g} mN, {after}"


@dataclass(frozen=True)
class PapillaryData:
    length_m: float
    radius_m: float
    temperature_c: float
    twitches: tuple[Twitch, ...]

    @property
    def preloads_n(self) -> np.ndarray:
        return np.unique([t.preload_n for t in self.twitches])


def noise_sd(values: np.ndarray) -> float:
    """Robust SD of white noise on a smooth signal: 1.4826 MAD of second differences / sqrt(6)."""
    second = np.diff(np.asarray(values, dtype=float), 2)
    return float(1.4826 * np.median(np.abs(second - np.median(second))) / np.sqrt(6.0))


def read_specimen(path: str | Path) -> dict:
    return read_yaml(path, SPECIMEN_SCHEMA)


def read_papillary(twitches_csv: str | Path, specimen_yaml: str | Path) -> PapillaryData:
    """Read and check both files; lengths and forces are converted to m and N."""
    specimen = read_specimen(specimen_yaml)
    columns = read_csv_columns(
        twitches_csv,
        numeric=("preload_mn", "time_s", "length_mm", "force_mn"),
        optional_numeric=("afterload_mn",),
    )
    preload, afterload = columns["preload_mn"], columns["afterload_mn"]
    key = np.stack([preload, np.where(np.isnan(afterload), np.inf, afterload)], axis=1)
    starts = np.flatnonzero(np.r_[True, np.any(key[1:] != key[:-1], axis=1)])
    ends = np.r_[starts[1:], key.shape[0]]
    seen: set[tuple[float, float]] = set()
    twitches = []
    for start, end in zip(starts, ends, strict=True):
        pair = (float(key[start, 0]), float(key[start, 1]))
        where = f"rows {start + 2}-{end + 1}"
        if pair in seen:
            raise InputError(
                twitches_csv,
                "preload_mn/afterload_mn",
                f"twitch {pair} appears in two separate blocks ({where})",
            )
        seen.add(pair)
        if end - start < _MIN_SAMPLES:
            raise InputError(
                twitches_csv,
                "time_s",
                f"twitch at {where} has only {end - start} "
                f"samples (at least {_MIN_SAMPLES} needed)",
            )
        if pair[0] <= 0:
            raise InputError(twitches_csv, "preload_mn", f"must be > 0 at {where}, got {pair[0]}")
        if pair[1] <= pair[0]:
            raise InputError(
                twitches_csv,
                "afterload_mn",
                f"afterload {pair[1]} mN not above the preload {pair[0]} mN at {where}",
            )
        time_s = columns["time_s"][start:end]
        require_non_decreasing(twitches_csv, "time_s", time_s, strict=True, first_line=start + 2)
        twitch = Twitch(
            pair[0] * 1e-3,
            pair[1] * 1e-3,
            time_s,
            columns["length_mm"][start:end] * 1e-3,
            columns["force_mn"][start:end] * 1e-3,
        )
        _check_isotonic(twitches_csv, twitch, where)
        _check_rest(twitches_csv, twitch, where, specimen["length_mm"] * 1e-3)
        twitches.append(twitch)
    data = PapillaryData(
        specimen["length_mm"] * 1e-3,
        specimen["radius_mm"] * 1e-3,
        float(specimen["temperature_c"]),
        tuple(twitches),
    )
    _check_developed_stress(twitches_csv, specimen_yaml, data)
    return data


def _check_rest(path: str | Path, twitch: Twitch, where: str, unloaded_length_m: float) -> None:
    """Before the stimulus the lever holds the preload at a length of at least the unloaded one."""
    force_rest = float(np.median(twitch.force_n[:5]))
    if abs(force_rest - twitch.preload_n) > _REST_FORCE_SHARE * twitch.preload_n + 8.0 * noise_sd(
        twitch.force_n
    ):
        raise InputError(
            path,
            "force_mn",
            f"twitch at {where} ({twitch.label}): the force before the stimulus, "
            f"{force_rest * 1e3:.4g} mN, is not the preload (a unit other than mN?)",
        )
    stretch = float(np.median(twitch.length_m[:5])) / unloaded_length_m
    if not _REST_STRETCH[0] <= stretch < _REST_STRETCH[1]:
        raise InputError(
            path,
            "length_mm",
            f"twitch at {where} ({twitch.label}): the length before the stimulus is "
            f"{stretch:.4g} times the specimen's unloaded length_mm (expected "
            f"{_REST_STRETCH[0]:g} to {_REST_STRETCH[1]:g}; a unit other than mm?)",
        )


def _check_developed_stress(
    path: str | Path, specimen_yaml: str | Path, data: PapillaryData
) -> None:
    """The peak developed stress over the specimen's cross-section is one a cardiac
    muscle develops."""
    developed = max(float(np.max(t.force_n)) - t.preload_n for t in data.twitches)
    stress_kpa = developed / (np.pi * data.radius_m**2) / 1e3
    low, high = _DEVELOPED_STRESS_KPA
    if not low <= stress_kpa <= high:
        raise InputError(
            specimen_yaml,
            "radius_mm",
            f"the peak developed force of {path} ({developed * 1e3:.4g} mN) over "
            f"this cross-section is {stress_kpa:.3g} kPa, "
            f"outside {low:g}-{high:g} kPa for cardiac muscle (radius or force in another unit?)",
        )


def _check_isotonic(path: str | Path, twitch: Twitch, where: str) -> None:
    """An afterloaded twitch whose force exceeds the afterload must show an isotonic shortening."""
    if twitch.isometric:
        return
    force_sd, length_sd = noise_sd(twitch.force_n), noise_sd(twitch.length_m)
    length_p = float(np.median(twitch.length_m[:5]))
    overshoot = twitch.force_n.max() - twitch.afterload_n
    shortening = length_p - twitch.length_m.min()
    if (
        overshoot > 8.0 * force_sd + 0.02 * twitch.afterload_n
        and shortening < _SHORTENING_SDS * length_sd
    ):
        raise InputError(
            path,
            "afterload_mn",
            f"twitch at {where} ({twitch.label}): the force rises {overshoot * 1e3:.3g} mN "
            "above the afterload but the length never shortens (no isotonic phase)",
        )
