"""Build a :class:`~cardiocal.muscle.laws.MuscleLaw` from a config mapping (units in
the key names)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

import numpy as np

from cardiocal.errors import InputError
from cardiocal.muscle.curves import PiecewiseLinear
from cardiocal.muscle.laws import (
    CrossBridge,
    ExponentialPassive,
    MuscleLaw,
    Relaxation,
    SeriesElement,
    TwitchActivation,
)


def _number(
    section: Mapping[str, Any],
    key: str,
    source: str | Path | None,
    where: str,
    positive: bool = True,
) -> float:
    if key not in section:
        raise InputError(source, f"{where}.{key}", "missing")
    try:
        value = float(section[key])
    except (TypeError, ValueError):
        raise InputError(source, f"{where}.{key}", f"not a number: {section[key]!r}") from None
    if not np.isfinite(value):
        raise InputError(source, f"{where}.{key}", f"not a finite number: {value}")
    if positive and not value > 0:
        raise InputError(source, f"{where}.{key}", f"must be > 0, got {value}")
    return value


def law_from_config(
    section: Mapping[str, Any], source: str | Path | None = None, where: str = "law"
) -> MuscleLaw:
    """``section`` has sub-sections ``passive``, ``series``, ``crossbridge`` (with curve ``n0``),
    ``relaxation`` (with curve ``m0``) and ``activation``; see config/config.yaml ``fiber.law``."""

    def sub(name: str) -> Mapping[str, Any]:
        if not isinstance(section.get(name), Mapping):
            raise InputError(source, f"{where}.{name}", "missing section")
        return section[name]

    p, s, c, r, a = (
        sub(name) for name in ("passive", "series", "crossbridge", "relaxation", "activation")
    )

    def num(part, key, name, positive=True):
        return _number(part, key, source, f"{where}.{name}", positive)

    return MuscleLaw(
        passive=ExponentialPassive(
            num(p, "C0_pa", "passive"),
            num(p, "C1", "passive"),
            num(p, "C2_pa", "passive"),
            num(p, "C3", "passive"),
            num(p, "eta_pa_s", "passive", False),
        ),
        series=SeriesElement(num(s, "Es_pa", "series"), num(s, "mu_pa_s", "series", False)),
        crossbridge=CrossBridge(
            num(c, "k0_pa", "crossbridge"),
            num(c, "sigma0_pa", "crossbridge"),
            PiecewiseLinear.from_config(c.get("n0", {}), source, f"{where}.crossbridge.n0"),
        ),
        relaxation=Relaxation(
            num(r, "alpha_r_s", "relaxation"),
            PiecewiseLinear.from_config(r.get("m0", {}), source, f"{where}.relaxation.m0"),
        ),
        activation=TwitchActivation(
            num(a, "k_atp_per_s", "activation"),
            num(a, "k_rs_per_s", "activation"),
            num(a, "onset_s", "activation", False),
            num(a, "duration_s", "activation"),
            num(a, "ramp_s", "activation"),
        ),
    )


def law_to_config(law: MuscleLaw) -> dict[str, Any]:
    """The inverse of :func:`law_from_config` for a law with scalar parameters (floats, lists)."""
    f = float
    return {
        "passive": {
            "C0_pa": f(law.passive.C0_pa),
            "C1": f(law.passive.C1),
            "C2_pa": f(law.passive.C2_pa),
            "C3": f(law.passive.C3),
            "eta_pa_s": f(law.passive.eta_pa_s),
        },
        "series": {"Es_pa": f(law.series.Es_pa), "mu_pa_s": f(law.series.mu_pa_s)},
        "crossbridge": {
            "k0_pa": f(law.crossbridge.k0_pa),
            "sigma0_pa": f(law.crossbridge.sigma0_pa),
            "n0": {
                "strain": list(law.crossbridge.n0.strain),
                "value": [f(v) for v in law.crossbridge.n0.value],
            },
        },
        "relaxation": {
            "alpha_r_s": f(law.relaxation.alpha_r_s),
            "m0": {
                "strain": list(law.relaxation.m0.strain),
                "value": [f(v) for v in law.relaxation.m0.value],
            },
        },
        "activation": {
            "k_atp_per_s": f(cast(TwitchActivation, law.activation).k_atp_per_s),
            "k_rs_per_s": f(cast(TwitchActivation, law.activation).k_rs_per_s),
            "onset_s": f(cast(TwitchActivation, law.activation).onset_s),
            "duration_s": f(cast(TwitchActivation, law.activation).duration_s),
            "ramp_s": f(cast(TwitchActivation, law.activation).ramp_s),
        },
    }
