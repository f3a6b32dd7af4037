"""Verification of the FE solver, above it: exact solutions (:mod:`~cardiocal.verification.exact`,
Rivlin's extension and torsion), an independent code (:mod:`~cardiocal.verification.calculix`,
CalculiX on the same mesh), the Land et al. 2015 cardiac benchmark
(:mod:`~cardiocal.verification.land2015`), and ``cardiocal verify``'s runs of them
(:mod:`~cardiocal.verification.verify`). The solver package ``cardiocal.fe`` imports nothing from
here; these modules may use the mesh generators and the plots."""

from cardiocal.verification.exact import RivlinExtensionTorsion

__all__ = ["RivlinExtensionTorsion"]
