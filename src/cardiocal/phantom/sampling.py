"""Which sample points the (curved P2) mesh contains.

Points near a curved boundary (tagged-image pixels at the wall's edge, points on the true
surface) can lie a hair outside the P2 mesh, where :func:`cardiocal.fe.post.locate` refuses them.
"""

from __future__ import annotations

import numpy as np

from cardiocal.fe.post import find_elements


def locate_inside(
    solution, points_mm: np.ndarray
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Boolean mask over the points (3, n) that lie in the mesh of ``solution`` (or any object with
    its ``space``), and the kept points' elements and reference coordinates (the ``location`` of
    :func:`cardiocal.fe.post.evaluate`), from one search of them all
    (:func:`cardiocal.fe.post.find_elements`)."""
    cells, local = find_elements(solution, points_mm)
    keep = cells >= 0
    return keep, (cells[keep], local[:, keep])
