"""gmsh P2 test geometries: curved mid-side nodes on the CAD surfaces, named faces, exact-ish
volume."""

import numpy as np
import pytest
from skfem import Basis, ElementTetP2

from cardiocal.errors import InputError
from cardiocal.mesh import primitives


def test_tube_nodes_lie_on_the_cylinders(tube_mesh):
    basis = Basis(tube_mesh, ElementTetP2())
    assert set(tube_mesh.boundaries) == {"bottom", "top", "inner", "outer"}
    for name, radius in (("inner", 10.0), ("outer", 20.0)):
        x = basis.doflocs[:, basis.get_dofs(name).all()]
        np.testing.assert_allclose(np.hypot(x[0], x[1]), radius, rtol=1e-12)
    for name, z in (("bottom", 0.0), ("top", 30.0)):
        x = basis.doflocs[:, basis.get_dofs(name).all()]
        np.testing.assert_allclose(x[2], z, atol=1e-12)
    # curved P2 geometry: volume error far below the straight-sided one (O(h^2) ~ 1e-2 here)
    assert basis.dx.sum() == pytest.approx(np.pi * (20.0**2 - 10.0**2) * 30.0, rel=1e-4)


def test_solid_cylinder_and_beam_faces():
    cylinder = primitives.solid_cylinder(5.0, 10.0, 3.0)
    assert set(cylinder.boundaries) == {"bottom", "top", "lateral"}
    beam = primitives.beam(2.0, 1.0, 1.0, 0.5)
    assert set(beam.boundaries) == {f"{a}{s}" for a in "xyz" for s in ("min", "max")}
    facets = beam.facets[:, beam.boundaries["xmax"]]
    np.testing.assert_allclose(beam.p[0, facets], 2.0)
    total = sum(len(v) for v in beam.boundaries.values())
    assert total == len(beam.boundary_facets())


def test_bad_dimensions():
    with pytest.raises(InputError, match="outer_radius_mm: must exceed inner_radius_mm"):
        primitives.thick_tube(10.0, 5.0, 10.0, 2.0)
    with pytest.raises(InputError, match="h_mm: must be a positive number"):
        primitives.solid_cylinder(5.0, 10.0, 0.0)
