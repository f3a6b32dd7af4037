"""Small curved meshes shared by the FE tests (built once per session by gmsh)."""

import pytest

from cardiocal.mesh import primitives


@pytest.fixture(scope="session")
def beam_mesh():
    return primitives.beam(4.0, 1.0, 1.0, 0.5)


@pytest.fixture(scope="session")
def tube_mesh():
    return primitives.thick_tube(10.0, 20.0, 30.0, 6.0)
