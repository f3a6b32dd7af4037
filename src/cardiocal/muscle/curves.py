"""Parameterised constitutive curves (n0(ec), m0(ec)) given in config, not in code.

A curve is piecewise linear through knots at fixed strains; beyond the end knots it is constant.
The knot values may carry a leading batch axis so that one solver call runs many parameter sets
(finite-difference Jacobians of the calibration run as one batched simulation).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.errors import InputError


@dataclass(frozen=True)
class PiecewiseLinear:
    """y(x) linear between knots ``(strain[k], value[..., k])``, constant outside
    ``[strain[0], strain[-1]]``.

    ``value`` has shape ``(K,)`` (one curve) or ``(B, K)`` (one curve per batch member).
    """

    strain: tuple[float, ...]
    value: np.ndarray

    def __post_init__(self) -> None:
        knots = np.asarray(self.strain, dtype=float)
        if knots.ndim != 1 or knots.size < 2 or np.any(np.diff(knots) <= 0):
            raise ValueError(f"curve knots must be >= 2 increasing strains, got {self.strain!r}")
        value = np.asarray(self.value, dtype=float)
        if value.shape[-1] != knots.size:
            raise ValueError(f"curve has {knots.size} knots but values of shape {value.shape}")
        object.__setattr__(self, "value", value)

    @classmethod
    def from_config(
        cls, section: Mapping[str, Any], source: str | Path | None, field: str
    ) -> PiecewiseLinear:
        """Build from ``{strain: [...], value: [...]}``; bad knots raise a one-line
        :class:`InputError`."""
        try:
            return cls(
                tuple(float(s) for s in section["strain"]),
                np.asarray(section["value"], dtype=float),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise InputError(
                source, field, f"expected {{strain: [increasing], value: [same length]}}: {error}"
            ) from None

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value and slope at ``x`` of shape ``(B, M)`` (or broadcastable with the batch
        of ``value``)."""
        knots = np.asarray(self.strain)
        x = np.asarray(x, dtype=float)
        index = np.minimum(np.maximum(np.searchsorted(knots, x) - 1, 0), knots.size - 2)
        x0, x1 = knots[index], knots[index + 1]
        if self.value.ndim == 1:
            v0, v1 = self.value[index], self.value[index + 1]
        else:
            batch = self.value.shape[0]
            flat = index.reshape(batch, -1)
            v0 = np.take_along_axis(self.value, flat, axis=1).reshape(x.shape)
            v1 = np.take_along_axis(self.value, flat + 1, axis=1).reshape(x.shape)
        slope = (v1 - v0) / (x1 - x0)
        inside = (x >= knots[0]) & (x <= knots[-1])
        t = np.minimum(np.maximum((x - x0) / (x1 - x0), 0.0), 1.0)
        return v0 + t * (v1 - v0), np.where(inside, slope, 0.0)

    def with_values(self, value: Sequence[float] | np.ndarray) -> PiecewiseLinear:
        return PiecewiseLinear(self.strain, np.asarray(value, dtype=float))
