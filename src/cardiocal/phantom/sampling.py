"""Which sample points the (curved P2) mesh contains.

Points near a curved boundary (tagged-image pixels at the wall's edge, points on the true
surface) can lie a hair outside the P2 mesh, where :func:`cardiocal.fe.post.locate` refuses them.
"""

from __future__ import annotations

import numpy as np

from cardiocal.errors import InputError
from cardiocal.fe.post import locate


def inside_mesh(solution, points_mm: np.ndarray) -> np.ndarray:
    """Boolean mask over the points (3, n) that lie in the mesh of ``solution`` (or any object with
    its ``space``): points ``locate`` rejects are dropped one at a time, by the index it names."""
    keep = np.ones(points_mm.shape[1], dtype=bool)
    while keep.any():
        try:
            locate(solution, points_mm[:, keep])
            return keep
        except InputError as error:  # "point <i> [...] mm lies outside": i indexes the kept points
            keep[np.flatnonzero(keep)[int(str(error).split("point ")[1].split()[0])]] = False
    return keep
