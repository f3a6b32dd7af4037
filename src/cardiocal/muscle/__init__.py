"""The muscle law of Caruel et al. 2013 (section 1): cross-bridge moments, load-dependent
relaxation, Hill-Maxwell series element and passive laws, as composable dataclasses."""

from cardiocal.muscle.batch import get_parameter, take, with_parameters
from cardiocal.muscle.config import law_from_config, law_to_config
from cardiocal.muscle.curves import PiecewiseLinear
from cardiocal.muscle.laws import (
    SPHERICAL,
    UNIAXIAL,
    CrossBridge,
    ExponentialPassive,
    MuscleLaw,
    NeoHookeanPassive,
    ReducedKinematics,
    Relaxation,
    SeriesElement,
    TwitchActivation,
    TwitchContext,
)

__all__ = [
    "SPHERICAL",
    "UNIAXIAL",
    "CrossBridge",
    "ExponentialPassive",
    "MuscleLaw",
    "NeoHookeanPassive",
    "PiecewiseLinear",
    "ReducedKinematics",
    "Relaxation",
    "SeriesElement",
    "TwitchActivation",
    "TwitchContext",
    "get_parameter",
    "law_from_config",
    "law_to_config",
    "take",
    "with_parameters",
]
