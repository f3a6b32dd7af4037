"""Incompressible hyperelastic finite elements: the phantom's physics (Zhu et al. 2014, section 4).

Quasi-static, total Lagrangian, Taylor-Hood P2 displacement / P1 pressure on curved 10-node
tetrahedra (scikit-fem ``MeshTet2`` with named boundaries), exactly incompressible (pressure as
Lagrange multiplier) or nearly incompressible (``Options(bulk_modulus_kpa=...)``). Units: mm, kPa,
mN (= kPa mm^2), load parameter in s or any increasing number.

Typical use (the phantom: base fixed, apex plane driven by eq. 1)::

    from cardiocal import fe
    bcs = [fe.Fixed("base"),
           fe.RigidMotion("apex", axis_point_mm=(0, 0, -70), axis_direction=(0, 0, 1),
                          theta_rad=theta_of_t, w_mm=w_of_t)]
    solution = fe.solve_quasistatic(mesh, fe.NeoHookean(mu_kpa=...), bcs, load_steps=times_s)
    u_markers = fe.evaluate(solution, markers_mm, step=k).displacement_mm
    volume = fe.cavity_volume(solution, "endocardium", step=k)
    fe.write_xdmf("results/phantom.xdmf", solution)

Public API
    laws:        NeoHookean, MooneyRivlin, Yeoh, Gent (each a strain energy W(I1, I2));
                 Guccione, HolzapfelOgden, ActiveStress, CardiacModel (with a fibre field)
    fibres:      FibreField, uniform_fibres, ellipsoid_fibres, TruncatedEllipsoid
    conditions:  Fixed, RigidMotion, PrescribedDisplacement, Spring (Robin: elastic support or a
                 compliant bond to a moving anchor), Pressure, piecewise_linear
    solving:     Options, Problem, solve_quasistatic, Solution
    sensitivity: sensitivities (tangent-linear du/dtheta of a solution), Sensitivities,
                 flexibility_sensitivity (du/df of making a prescribed face a support
                 of flexibility f)
    results:     reaction, evaluate (locate: once for many steps), point_sensitivities,
                 element_fields, cylindrical_components, line_points,
                 cavity_volume, write_hdf5, write_xdmf
"""

from cardiocal.fe.boundary import (
    Fixed,
    PrescribedDisplacement,
    Pressure,
    RigidMotion,
    Spring,
    piecewise_linear,
)
from cardiocal.fe.cardiac_laws import ActiveStress, CardiacModel, Guccione, HolzapfelOgden
from cardiocal.fe.fibres import FibreField, TruncatedEllipsoid, ellipsoid_fibres, uniform_fibres
from cardiocal.fe.materials import Gent, MooneyRivlin, NeoHookean, Yeoh
from cardiocal.fe.post import (
    PointValues,
    cavity_volume,
    cylindrical_components,
    element_fields,
    evaluate,
    line_points,
    locate,
    point_sensitivities,
    reaction,
    write_hdf5,
    write_xdmf,
)
from cardiocal.fe.sensitivity import Sensitivities, flexibility_sensitivity, sensitivities
from cardiocal.fe.solver import IterationRecord, Options, Problem, Solution, solve_quasistatic

__all__ = [
    "ActiveStress",
    "CardiacModel",
    "FibreField",
    "Fixed",
    "Guccione",
    "HolzapfelOgden",
    "TruncatedEllipsoid",
    "ellipsoid_fibres",
    "uniform_fibres",
    "Gent",
    "IterationRecord",
    "MooneyRivlin",
    "NeoHookean",
    "Options",
    "PointValues",
    "PrescribedDisplacement",
    "Pressure",
    "Problem",
    "RigidMotion",
    "Sensitivities",
    "Solution",
    "Spring",
    "Yeoh",
    "cavity_volume",
    "cylindrical_components",
    "element_fields",
    "evaluate",
    "flexibility_sensitivity",
    "line_points",
    "locate",
    "piecewise_linear",
    "point_sensitivities",
    "reaction",
    "sensitivities",
    "solve_quasistatic",
    "write_hdf5",
    "write_xdmf",
]
