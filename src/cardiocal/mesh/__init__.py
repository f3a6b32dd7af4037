"""Segmented body -> smooth surface -> tagged 10-node tetrahedral mesh (gmsh), import,
volumes, quality.

Entry points: :func:`build_mesh` (segmentation to :class:`PhantomMesh`), :func:`import_mesh` (a
user's mesh through meshio), :func:`load_phantom_mesh` (``results/mesh/phantom.h5`` as skfem
``MeshTet2`` with boundaries base, apex, lv_endo, rv_endo, epi), :func:`cavity_volume_ml`.
"""

from cardiocal.mesh.build import MeshSettings, build_mesh
from cardiocal.mesh.measure import cavity_volume_ml, quality_table, tet_quality
from cardiocal.mesh.store import PhantomMesh, export_vtu, import_mesh, load_phantom_mesh
from cardiocal.mesh.tags import TAGS

__all__ = [
    "MeshSettings",
    "PhantomMesh",
    "TAGS",
    "build_mesh",
    "cavity_volume_ml",
    "export_vtu",
    "import_mesh",
    "load_phantom_mesh",
    "quality_table",
    "tet_quality",
]
