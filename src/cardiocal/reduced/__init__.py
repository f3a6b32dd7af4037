"""Reduced models of Caruel et al. 2013 (section 2): the 1D fibre of the
papillary-muscle protocol."""

from cardiocal.reduced.fiber1d import (
    ISOMETRIC_CONTRACTION,
    ISOMETRIC_RELAXATION,
    ISOTONIC,
    PHASE_NAMES,
    Fiber,
    Protocol,
    TwitchSimulation,
    passive_stretch,
    simulate_twitches,
)

__all__ = [
    "ISOMETRIC_CONTRACTION",
    "ISOMETRIC_RELAXATION",
    "ISOTONIC",
    "PHASE_NAMES",
    "Fiber",
    "Protocol",
    "TwitchSimulation",
    "passive_stretch",
    "simulate_twitches",
]
