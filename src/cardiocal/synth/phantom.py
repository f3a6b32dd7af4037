"""Truth geometry of the bi-ventricular hydrogel phantom and its MRI short-axis stack.

The shape is the idealised bi-ventricular ellipsoid of cardiac-geometries-core
(:func:`cardiac_geometries_core.biv_ellipsoid`): an LV ellipsoidal shell centred at the origin, an
RV ellipsoidal shell centred at ``(rv_offset_x, 0, 0)`` (the +x side), the RV cavity trimmed by the
LV outer surface (so the septum is LV wall), each wall of uniform thickness subtracted from the
radii, and the base cut by the plane z = 0 (``base_cut_z``). To that we add the truncated apex of
Zhu et al. (2014, Fig 1(c)): the plane z = ``apex_plane.centre_mm[2]`` cuts the LV tip, leaving the
circular apex-plane disk that carries the drive. Phantom coordinates are mm, long axis z, phantom
in -70 <= z <= 0.

The same constructive solid geometry is evaluated pointwise (quadric inequalities, for rendering
the MRI and the truth masks) and integrated semi-analytically (the truth cavity and wall volumes).
The workflow never sees this module; tests compare its findings with it.

MRI (Zhu 2014, section 2): 37 short-axis slices, 1.3 x 1 x 2 mm, field of view 162 x 200 mm,
PVA hydrogel brighter than the water of the tank and of the cavities; rendered by
:func:`cardiocal.imaging.mri.render_stack`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

from cardiocal.errors import InputError

TRUTH_FILE = Path("data/truth/truth.yaml")


@dataclass(frozen=True)
class PhantomGeometry:
    """Bi-ventricular phantom: cardiac-geometries-core's ``biv_ellipsoid`` plus an apex-plane cut.

    Inside of an ellipsoid with centre c and radii r: ``sum(((x - c) / r)**2) < 1``.
    Solid = (LV_out U RV_out) minus LV_in minus (RV_in minus LV_out), within
    ``apex_z_mm <= z <= base_z_mm``.
    """

    lv_radii_mm: tuple[float, float, float]
    lv_wall_mm: float
    rv_offset_x_mm: float
    rv_radii_mm: tuple[float, float, float]
    rv_wall_mm: float
    base_z_mm: float = 0.0
    apex_z_mm: float = -70.0
    apex_radius_mm: float = 12.0

    def __post_init__(self) -> None:
        rx, ry, rz = self.lv_radii_mm
        if self.apex_z_mm >= self.base_z_mm or -self.apex_z_mm >= rz:
            raise InputError(
                TRUTH_FILE,
                "phantom_geometry",
                "apex plane must lie between the base and the LV tip",
            )
        radius = rx * np.sqrt(1.0 - (self.apex_z_mm / rz) ** 2)
        if not (np.isclose(rx, ry) and abs(radius - self.apex_radius_mm) < 0.01):
            raise InputError(
                TRUTH_FILE,
                "phantom_geometry.lv_radii_mm",
                "LV outer surface meets the apex plane at radius "
                f"{radius:.3f} mm, apex_plane says {self.apex_radius_mm} mm "
                "(need equal x/y radii and rz = -z_apex / sqrt(1 - (r/rx)^2))",
            )
        if rz - self.lv_wall_mm >= -self.apex_z_mm:
            raise InputError(
                TRUTH_FILE, "phantom_geometry.lv_wall_mm", "LV cavity reaches the apex plane"
            )
        if self.rv_radii_mm[2] >= -self.apex_z_mm:
            raise InputError(
                TRUTH_FILE, "phantom_geometry.rv_radii_mm", "RV reaches the apex plane"
            )

    @classmethod
    def from_truth(cls, truth: dict[str, Any]) -> PhantomGeometry:
        """Geometry from ``truth.yaml`` (keys ``phantom_geometry`` and ``apex_plane``)."""
        try:
            g = truth["phantom_geometry"]
            apex = truth["apex_plane"]
            return cls(
                lv_radii_mm=cast(
                    tuple[float, float, float], tuple(float(v) for v in g["lv_radii_mm"])
                ),
                lv_wall_mm=float(g["lv_wall_mm"]),
                rv_offset_x_mm=float(g["rv_offset_x_mm"]),
                rv_radii_mm=cast(
                    tuple[float, float, float], tuple(float(v) for v in g["rv_radii_mm"])
                ),
                rv_wall_mm=float(g["rv_wall_mm"]),
                base_z_mm=float(g.get("base_z_mm", 0.0)),
                apex_z_mm=float(apex["centre_mm"][2]),
                apex_radius_mm=float(apex["radius_mm"]),
            )
        except KeyError as error:
            raise InputError(TRUTH_FILE, str(error.args[0]), "missing key") from None

    # -- the quadrics -------------------------------------------------------------------------
    @property
    def lv_inner_radii_mm(self) -> np.ndarray:
        return np.asarray(self.lv_radii_mm) - self.lv_wall_mm

    @property
    def rv_inner_radii_mm(self) -> np.ndarray:
        return np.asarray(self.rv_radii_mm) - self.rv_wall_mm

    @property
    def rv_centre_mm(self) -> np.ndarray:
        return np.array([self.rv_offset_x_mm, 0.0, 0.0])

    def ellipsoids(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Name -> (centre, radii) of the four ellipsoids, mm."""
        zero = np.zeros(3)
        return {
            "lv_outer": (zero, np.asarray(self.lv_radii_mm, float)),
            "lv_inner": (zero, self.lv_inner_radii_mm),
            "rv_outer": (self.rv_centre_mm, np.asarray(self.rv_radii_mm, float)),
            "rv_inner": (self.rv_centre_mm, self.rv_inner_radii_mm),
        }

    def level(self, name: str, points: np.ndarray) -> np.ndarray:
        """``sum(((x - c)/r)**2) - 1`` of ellipsoid ``name`` at ``points`` (..., 3): < 0 inside."""
        centre, radii = self.ellipsoids()[name]
        return np.sum(((np.asarray(points) - centre) / radii) ** 2, axis=-1) - 1.0

    def distance_to(self, name: str, points: np.ndarray) -> np.ndarray:
        """First-order distance (mm) of ``points`` to the surface of ellipsoid ``name``:
        |f| / |grad f|."""
        centre, radii = self.ellipsoids()[name]
        q = (np.asarray(points) - centre) / radii
        f = np.sum(q**2, axis=-1) - 1.0
        grad = np.linalg.norm(2.0 * q / radii, axis=-1)
        return np.abs(f) / np.maximum(grad, 1e-12)

    def regions(self, points: np.ndarray) -> dict[str, np.ndarray]:
        """Boolean masks of the solid (hydrogel) and of the two cavities at ``points`` (..., 3)."""
        points = np.asarray(points, dtype=float)
        z = points[..., 2]
        slab = (z <= self.base_z_mm) & (z >= self.apex_z_mm)
        lv_out = self.level("lv_outer", points) < 0
        lv_in = self.level("lv_inner", points) < 0
        rv_out = self.level("rv_outer", points) < 0
        rv_in = self.level("rv_inner", points) < 0
        lv_cavity = lv_in & slab
        rv_cavity = rv_in & ~lv_out & slab
        solid = (lv_out | rv_out) & slab & ~lv_cavity & ~rv_cavity
        return {"solid": solid, "lv_cavity": lv_cavity, "rv_cavity": rv_cavity}

    def fraction(
        self,
        region: str,
        centres: np.ndarray,
        spacing_mm: np.ndarray,
        samples: tuple[int, int, int],
    ) -> np.ndarray:
        """Fraction of each box voxel (centre, spacing) inside ``region``, by midpoint
        sub-sampling."""
        centres = np.asarray(centres, float)
        offsets = np.stack(
            np.meshgrid(
                *[
                    ((np.arange(n) + 0.5) / n - 0.5) * h
                    for n, h in zip(samples, spacing_mm, strict=True)
                ],
                indexing="ij",
            ),
            axis=-1,
        ).reshape(-1, 3)
        total = np.zeros(centres.shape[:-1])
        for offset in offsets:
            total += self.regions(centres + offset)[region]
        return total / len(offsets)

    def half_widths_y(self, x: np.ndarray, z: np.ndarray) -> dict[str, np.ndarray]:
        """Half-length in y of each ellipsoid's chord at (x, z): every centre has y = 0, so each
        chord is the interval [-Y, Y] with
        ``Y = r_y sqrt(max(0, 1 - ((x-c_x)/r_x)^2 - (z/r_z)^2))``."""
        out = {}
        for name, (centre, radii) in self.ellipsoids().items():
            q = 1.0 - ((x - centre[0]) / radii[0]) ** 2 - ((z - centre[2]) / radii[2]) ** 2
            out[name] = radii[1] * np.sqrt(np.clip(q, 0.0, None))
        return out

    def volumes_ml(self, step_mm: float = 0.05) -> dict[str, float]:
        """Volumes (mL) of the solid and of the LV and RV cavities between the base and apex planes.

        The chords in y are centred intervals, so the y-length of every region is exact:
        LV cavity ``2 Y_lvi``, RV cavity ``2 max(0, Y_rvi - Y_lvo)`` (RV_in minus LV_out),
        solid ``2 max(Y_lvo, Y_rvo)`` minus both cavities. The remaining (x, z) integral is a
        midpoint rule on a ``step_mm`` grid (error ~ step^1.5 at the square-root edges: < 1e-4
        relative at 0.05 mm). A cavity volume is the volume enclosed by the endocardium and the
        base plane, the cap the workflow's volume computation uses.
        """
        x_lo = min(-self.lv_radii_mm[0], self.rv_offset_x_mm - self.rv_radii_mm[0])
        x_hi = max(self.lv_radii_mm[0], self.rv_offset_x_mm + self.rv_radii_mm[0])
        xs = np.arange(x_lo, x_hi, step_mm) + step_mm / 2
        zs = np.arange(self.apex_z_mm, self.base_z_mm, step_mm) + step_mm / 2
        totals = {"solid": 0.0, "lv_cavity": 0.0, "rv_cavity": 0.0}
        for chunk in np.array_split(zs, max(1, zs.size // 200)):
            z, x = np.meshgrid(chunk, xs, indexing="ij")
            y = self.half_widths_y(x, z)
            lv = 2.0 * y["lv_inner"]
            rv = 2.0 * np.clip(y["rv_inner"] - y["lv_outer"], 0.0, None)
            shell = 2.0 * np.maximum(y["lv_outer"], y["rv_outer"])
            totals["lv_cavity"] += lv.sum()
            totals["rv_cavity"] += rv.sum()
            totals["solid"] += (shell - lv - rv).sum()
        return {name: float(value * step_mm**2 / 1000.0) for name, value in totals.items()}


@dataclass(frozen=True)
class MriProtocol:
    """Short-axis stack of Zhu et al. (2014, section 2) and the scanner effects rendered into it."""

    shape_xyz: tuple[int, int, int] = (125, 200, 37)
    spacing_mm: tuple[float, float, float] = (1.3, 1.0, 2.0)
    first_voxel_centre_mm: tuple[float, float, float] = (-69.6, -99.5, -71.0)
    gel_signal: float = 1000.0
    water_signal: float = 350.0
    noise_sd: float = 25.0
    psf_sd_voxels: float = 0.5
    bias_amplitude: float = 0.12
    subsamples: tuple[int, int, int] = (3, 3, 4)
    bubbles: int = 6
    bubble_radius_mm: tuple[float, float] = (0.8, 1.6)
    vial_centre_mm: tuple[float, float, float] = (-50.0, -80.0, -30.0)
    vial_radius_mm: float = 4.0
    vial_length_mm: float = 16.0
    drive_disk_radius_mm: float = 15.0
    drive_disk_thickness_mm: float = 6.0

    @classmethod
    def from_truth(cls, truth: dict[str, Any]) -> MriProtocol:
        settings = dict(truth.get("mri", {}))
        for key in (
            "shape_xyz",
            "spacing_mm",
            "first_voxel_centre_mm",
            "subsamples",
            "bubble_radius_mm",
            "vial_centre_mm",
        ):
            if key in settings:
                settings[key] = tuple(settings[key])
        known = set(cls.__dataclass_fields__)
        unknown = set(settings) - known
        if unknown:
            raise InputError(TRUTH_FILE, f"mri.{sorted(unknown)[0]}", "unknown key")
        return cls(**settings)

    def voxel_centres(self) -> np.ndarray:
        """Voxel centres (nz, ny, nx, 3) in mm (array order z, y, x, as SimpleITK's numpy view)."""
        axes = [
            self.first_voxel_centre_mm[i] + self.spacing_mm[i] * np.arange(self.shape_xyz[i])
            for i in range(3)
        ]
        z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
        return np.stack([x, y, z], axis=-1)


def truth_masks(geometry: PhantomGeometry, protocol: MriProtocol) -> dict[str, np.ndarray]:
    """Voxels (z, y, x) whose volume is at least half solid / LV cavity / RV cavity.

    The sub-sampled fraction is computed only where a voxel's centre disagrees with one of its 26
    neighbours' (the boundary layer); elsewhere the voxel lies wholly on its centre's side.
    """
    from scipy import ndimage

    centres = protocol.voxel_centres()
    spacing = np.asarray(protocol.spacing_mm)
    at_centre = geometry.regions(centres)
    out = {}
    for name in ("solid", "lv_cavity", "rv_cavity"):
        mask = at_centre[name]
        cube = np.ones((3, 3, 3), bool)
        layer = ndimage.binary_dilation(mask, cube) & ~ndimage.binary_erosion(
            mask, cube, border_value=1
        )
        mask = mask.copy()
        mask[layer] = geometry.fraction(name, centres[layer], spacing, protocol.subsamples) >= 0.5
        out[name] = mask
    return out


def _bubbles(
    geometry: PhantomGeometry, protocol: MriProtocol, rng: np.random.Generator
) -> list[tuple[np.ndarray, float]]:
    """Air bubbles trapped in the hydrogel: small spheres fully inside the wall."""
    found: list[tuple[np.ndarray, float]] = []
    lo, hi = protocol.bubble_radius_mm
    directions = np.array(
        [[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], float
    )
    while len(found) < protocol.bubbles:
        centre = rng.uniform(
            [-35.0, -35.0, geometry.apex_z_mm + 5.0], [50.0, 35.0, geometry.base_z_mm - 5.0]
        )
        radius = rng.uniform(lo, hi)
        probe = centre + (radius + 1.5) * directions
        if geometry.regions(probe)["solid"].all():
            found.append((centre, radius))
    return found


def synthesize(
    truth: dict[str, Any], raw_dir: Path, seed: int, truth_run_dir: Path | None = None
) -> list[Path]:
    """Write ``mri/short_axis.nii.gz``: the phantom in its water tank as the scanner images it.

    Signal per voxel = sum over materials of (volume fraction x proton-density/T1 signal): hydrogel
    brighter than water, air bubbles and the plastic drive disk below the apex plane dark; then
    the in-plane point-spread function, a smooth multiplicative receive-coil inhomogeneity and
    Rician magnitude noise (see :func:`cardiocal.imaging.mri.render_stack`).
    """
    from cardiocal.imaging.mri import render_stack, write_nifti

    geometry = PhantomGeometry.from_truth(truth)
    protocol = MriProtocol.from_truth(truth)
    rng = np.random.default_rng([seed, 4])
    bubbles = _bubbles(geometry, protocol, rng)
    vial_c = np.asarray(protocol.vial_centre_mm)
    apex_z = geometry.apex_z_mm

    def signal(points: np.ndarray) -> np.ndarray:
        gel = geometry.regions(points)["solid"]
        for centre, radius in bubbles:
            gel &= np.sum((points - centre) ** 2, axis=-1) > radius**2
        d = points - vial_c
        gel |= (d[..., 0] ** 2 + d[..., 1] ** 2 < protocol.vial_radius_mm**2) & (
            np.abs(d[..., 2]) < protocol.vial_length_mm / 2
        )
        r2 = points[..., 0] ** 2 + points[..., 1] ** 2
        z = points[..., 2]
        disk = (
            (r2 < protocol.drive_disk_radius_mm**2)
            & (z < apex_z)
            & (z > apex_z - protocol.drive_disk_thickness_mm)
        )
        water = ~gel & ~disk
        return protocol.gel_signal * gel + protocol.water_signal * water

    image = render_stack(
        signal=signal,
        shape_xyz=protocol.shape_xyz,
        spacing_mm=protocol.spacing_mm,
        first_voxel_centre_mm=protocol.first_voxel_centre_mm,
        subsamples=protocol.subsamples,
        psf_sd_voxels=protocol.psf_sd_voxels,
        bias_amplitude=protocol.bias_amplitude,
        noise_sd=protocol.noise_sd,
        rng=rng,
    )
    path = Path(raw_dir) / "mri" / "short_axis.nii.gz"
    write_nifti(image, path)
    return [path]
