"""Boundary conditions of the phantom simulation (Zhu 2014, section 4.2.3).

The apex plane follows the measured motion: every apex-plane node rotates by theta(t) about the
long axis through the apex-plane centre O and translates by w(t) along it — eq. 1 with r the
node's distance from O. The base plane is fixed (the paper's model) or, as the paper suspects of
the experiment, elastically supported: a spring foundation of stiffness k (kPa/mm) per unit area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cardiocal.fe.boundary import Fixed, PrescribedDisplacement, Spring
from cardiocal.motion import ApexMotionTable, apex_plane_displacement


def apex_drive(motion: ApexMotionTable, boundary: str = "apex") -> PrescribedDisplacement:
    """The apex-plane nodes follow w(t), theta(t) of the fitted motion by eq. 1."""

    def displacement(reference_mm: np.ndarray, time_s: float) -> np.ndarray:
        w_mm, theta_rad = motion.at(time_s)
        return apex_plane_displacement(reference_mm.T, motion.centre_mm, float(w_mm), float(theta_rad)).T

    return PrescribedDisplacement(boundary, displacement)


@dataclass(frozen=True)
class BaseSupport:
    """The base plane: fixed when ``stiffness_kpa_per_mm`` is None, else a spring foundation
    (the same stiffness normal and tangential to the plane)."""

    stiffness_kpa_per_mm: float | None = None
    boundary: str = "base"

    def conditions(self) -> list:
        if self.stiffness_kpa_per_mm is None:
            return [Fixed(self.boundary)]
        return [Spring(self.boundary, self.stiffness_kpa_per_mm)]
