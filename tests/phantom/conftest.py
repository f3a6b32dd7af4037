"""A tube standing in for the phantom: small, fast, with the phantom's boundary names.

Thick-walled tube (inner radius 10 mm, outer 20 mm) occupying -40 <= z <= 0 mm: base plane z = 0,
apex plane z = -40 (centre (0, 0, -40), drive radius 15 mm), ``lv_endo`` the bore, ``epi`` the
outside. The truth model is the shipped one with the geometry-dependent entries replaced.

The hidden-effect cases (tests/phantom/hidden_phantom.py) compute their truth on a finer
discretisation than the stage's 8 mm tube (:func:`truth_meshes`): the tube at 6 mm elements, and
the same tube standing on a pad (an annulus of the tube's section, ``PAD_MM`` thick, above the base
plane, meshed conformally with the tube; its far face is the ``base`` boundary).
"""

from __future__ import annotations

import copy

import gmsh
import numpy as np
import pytest

from cardiocal.mesh.primitives import _mesh, thick_tube
from cardiocal.synth.phantom_effects import TruthMeshes

LENGTH_MM = 40.0
INNER_MM, OUTER_MM = 10.0, 20.0
#: element size of the truth meshes of the hidden-effect cases (the stage's tube: 8 mm)
TRUTH_ELEMENT_MM = 6.0
#: thickness of the pad under the tube (base_compliance cases): one element layer of the truth mesh
PAD_MM = 6.0
#: the mesh and geometry terms as the coverage studies turn them on (``discrepancy_phantom.
#: mesh_error`` and ``geometry_error.radial_scale``; off in the shipped config, docs/discrepancy.md)
STUDY_MESH_ERROR = {"refine": True, "refinement": 1.5, "order": 2.0}
STUDY_GEOMETRY_RADIAL_SCALE = 0.05


def tube_phantom_mesh(element_size_mm: float):
    """The tube at an element size, placed and named like the phantom."""
    tube = thick_tube(INNER_MM, OUTER_MM, LENGTH_MM, element_size_mm)
    moved = tube.translated((0.0, 0.0, -LENGTH_MM))
    b = tube.boundaries
    return moved.with_boundaries(
        {"base": b["top"], "apex": b["bottom"], "lv_endo": b["inner"], "epi": b["outer"]}
    )


def padded_tube_mesh(element_size_mm: float, pad_mm: float):
    """The tube (-40 <= z <= 0) on a pad of its own section (0 <= z <= pad_mm), meshed as one body
    with a conforming interface at z = 0: ``base`` the pad's far face, ``apex``, ``lv_endo`` and
    ``epi`` the tube's faces as in :func:`tube_phantom_mesh`, ``pad_inner`` and ``pad_outer``."""

    def build() -> dict[str, list[int]]:
        occ = gmsh.model.occ
        annuli = []
        for z0, height in ((-LENGTH_MM, LENGTH_MM), (0.0, pad_mm)):
            outer, inner = (
                occ.addCylinder(0, 0, z0, 0, 0, height, OUTER_MM),
                occ.addCylinder(0, 0, z0, 0, 0, height, INNER_MM),
            )
            annuli += occ.cut([(3, outer)], [(3, inner)])[0]
        volumes, _ = occ.fragment(annuli[:1], annuli[1:])
        occ.synchronize()
        faces: dict[str, list[int]] = {}
        for _, tag in gmsh.model.getBoundary(volumes, combined=True, oriented=False):
            point = gmsh.model.getValue(2, tag, [0.0, 0.0])
            z = occ.getCenterOfMass(2, tag)[2]
            if abs(z - pad_mm) < 1e-6:
                name = "base"
            elif abs(z + LENGTH_MM) < 1e-6:
                name = "apex"
            else:
                inner = abs(np.hypot(point[0], point[1]) - INNER_MM) < abs(
                    np.hypot(point[0], point[1]) - OUTER_MM
                )
                name = (
                    ("lv_endo" if inner else "epi")
                    if z < 0
                    else ("pad_inner" if inner else "pad_outer")
                )
            faces.setdefault(name, []).append(tag)
        return faces

    return _mesh(build, element_size_mm)


@pytest.fixture(scope="session")
def truth_meshes():
    """The truth's discretisation of the hidden-effect cases (module docstring)."""
    return TruthMeshes(
        tube_phantom_mesh(TRUTH_ELEMENT_MM), padded_tube_mesh(TRUTH_ELEMENT_MM, PAD_MM), 0.0, PAD_MM
    )


@pytest.fixture(scope="session")
def tube_phantom():
    return tube_phantom_mesh(8.0)


@pytest.fixture(scope="session")
def tube_phantom_refined():
    """The stage's tube :data:`STUDY_MESH_ERROR` ``refinement`` times finer: the mesh of the stage's
    mesh error in the coverage studies."""
    return tube_phantom_mesh(8.0 / STUDY_MESH_ERROR["refinement"])


@pytest.fixture(scope="session")
def tube_phantom_at():
    """The tube at another element size (a function of the size in mm)."""
    return tube_phantom_mesh


@pytest.fixture(scope="session")
def tube_truth(truth):
    return tube_truth_of(truth)


def tube_truth_of(truth: dict) -> dict:
    """The shipped truth with the tube's geometry-dependent entries (module docstring)."""
    t = copy.deepcopy(truth)
    t["apex_plane"] = {"centre_mm": [0.0, 0.0, -LENGTH_MM], "radius_mm": 15.0}
    for case in t["apex_motion"]["cases"].values():
        case["w_extreme_mm"] = -8.0  # a shorter body: a smaller extension
    t["truth_run"] = {
        "shear_modulus_kpa": 36.75,
        "base_stiffness_kpa_per_mm": 4.0,
        "time_step_s": 0.1,
        "markers": {
            "camera": "top",
            "depth_axis": "+x",
            "depth_mm": 0.5,
            "surface": "epi",
            "seen_mm": {
                1: {"y": 4.0, "z": -8.0},
                2: {"y": -4.0, "z": -18.0},
                3: {"y": 3.0, "z": -28.0},
            },
        },
    }
    t["cameras"]["tracks"]["top"] = [1, 2, 3]
    return t
