"""Hidden effects in the phantom's camera data, written independently of the discrepancy stage.

A seeded draw (:func:`draw_effect`) picks one kind of effect, or none, with a magnitude a lab could
meet; :func:`tissue_motion` runs the truth FE model of the tissue and :func:`write_case` writes the
camera data in the documented formats (``markers/cameras.yaml``, ``markers/case_<X>.csv``,
data/raw/README.md). The stage under test sees only those files. Nothing here comes from
:mod:`cardiocal.discrepancy`: every effect has a functional form of its own, and the truth runs on
a finer discretisation than the stage's model.

Independent discretisation. The stage simulates on its own mesh (tests/phantom: the tube at 8 mm
elements, 0.1 s quasi-static steps, its cubic spline between the steps). The truth runs on meshes
the caller gives (:class:`TruthMeshes`; tests/phantom: the tube at 6 mm elements, about twice the
stage's element count, and that tube standing on a pad), at :data:`TRUTH_STEP_S` = 0.05 s steps,
interpolated to the camera frames by a periodic cubic spline (the drive is periodic, so a clock
offset reaches into the previous cycle instead of being clipped). Its markers sit 0.5 mm under the
outer surface of the truth mesh (the ray cast on its own facets), so their material points differ
from the model's by the two meshes' chordal sag.

Kinds (``KINDS``; the four candidate kinds first, then two effects that are no candidate):

    none                 the model's physics: base fixed, neo-Hookean gel, exact clock and camera
    base_compliance      the tube stands on a soft pad of thickness h (the caller's padded mesh),
                         fixed at its far face: a continuum, with the pad's normal stiffness raised
                         over its shear stiffness by incompressibility, not a Winkler spring; truth
                         value: its nominal shear compliance c = mu h / mu_pad in [4, 15] mm
    material_stiffening  exponential (Demiray 1972) gel, W = mu / (2 b) (exp(b (I1 - 3)) - 1),
                         b in [2, 4]; truth value: the small-strain equivalent of Yeoh's C2 / C1,
                         b / 2 (W = mu/2 [(I1 - 3) + b/2 (I1 - 3)^2 + ...])
    marker_time_offset   the marker camera's clock: stamp = (1 + drift) t + offset, offset 8-25 ms
                         either way, drift 0.05-0.2 % either way; truth value: the mean delay over
                         the frames (s)
    camera_scale         the marker camera is a pinhole at working distance D in [400, 1000] mm,
                         calibrated on a target plane at another depth than the markers, so that
                         at the markers' rest depth its scale is off by 3-8 % either way; the
                         magnification follows each marker's depth as it moves; truth value: the
                         scale error at the markers' mean rest depth
    camera_roll          (no candidate) the marker camera rolled about its optical axis by 1-3
                         degrees either way: the two in-plane components mix; truth value: degrees
    marker_slip          (no candidate) one marker's bead rattles in its socket: the bead follows
                         the tissue through a play of half-width 0.2-0.6 mm per axis (a backlash
                         operator); truth value: the play (mm)

The gel's shear modulus is drawn per seed (25-50 kPa, the stage assumes 36.75): under the drive
alone the neo-Hookean kinematics do not depend on it, the pad's compliance does (mu / mu_pad).

Coverage cases (:func:`draw_compliance_case`) ask another question: whether the stated interval of
the compliance covers its truth. Their base rests on a spring bed (:class:`SpringBed`), so the
truth is in the candidate's own terms, c = mu / k.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
from scipy.interpolate import CubicSpline
from skfem import MeshTet2

from cardiocal.fe import Fixed, NeoHookean, Options, Spring
from cardiocal.fe.kinematics import determinant_and_inverse_transpose, jacobian_second_derivative
from cardiocal.fe.materials import EnergyDerivatives, IsotropicLaw, Material
from cardiocal.motion.cameras import AXES, Camera
from cardiocal.phantom.simulate import simulate_cycle
from cardiocal.synth.markers import (
    TruthApexMotion,
    frame_times,
    render_tracks,
    rig_from_truth,
    write_cameras_yaml,
    write_tracks_csv,
)
from cardiocal.synth.truth_run import truth_marker_references, truth_motion_table

CANDIDATE_KINDS = ("base_compliance", "material_stiffening", "marker_time_offset", "camera_scale")
OUT_OF_LIST_KINDS = ("camera_roll", "marker_slip")
#: the draw cycles through the kinds so that every run of len(KINDS) seeds covers each once
KINDS = ("none",) + CANDIDATE_KINDS + OUT_OF_LIST_KINDS
#: quasi-static step of the truth runs (the stage's tube model takes 0.1 s)
TRUTH_STEP_S = 0.05


@dataclass(frozen=True)
class ExponentialGel(IsotropicLaw):
    """``W = mu / (2 b) (exp(b (I1 - 3)) - 1)`` (Demiray 1972, J. Biomech. 5, 309): shear modulus
    ``mu`` at small strain, stiffening exponentially with ``I1``; ``W_1 = mu/2 exp(b (I1 - 3))``,
    ``W_11 = b W_1``."""

    mu_kpa: float
    b: float

    uses_i2 = False

    def energy(self, I1: np.ndarray, I2: np.ndarray) -> np.ndarray:
        return 0.5 * self.mu_kpa / self.b * np.expm1(self.b * (I1 - 3.0))

    def derivatives(self, I1: np.ndarray, I2: np.ndarray) -> EnergyDerivatives:
        w1 = 0.5 * self.mu_kpa * np.exp(self.b * (I1 - 3.0))
        return EnergyDerivatives(w1=w1, w11=self.b * w1)


def _reference_stress_kpa(law: Material, isochoric: bool) -> float:
    """The isotropic stress ``P(I)[0, 0]`` of a law at rest (``2 W_1 + 4 W_2`` with the invariants
    of C, 0 with isochoric ones): the pressure the solver starts from balances it."""
    stress, _ = law.stress_and_tangent(np.eye(3)[None], isochoric, tangent=False)
    return float(stress[0, 0, 0])


@dataclass(frozen=True)
class TwoRegions:
    """One law in the elements of ``second_cells`` (a boolean mask over the mesh's elements),
    another everywhere else: the FE evaluates a law chunk by chunk with the chunk's element slice.

    Reference pressure: the solver starts from the one pressure that balances the law at rest, and
    its pressure field is continuous, so it cannot jump at the interface to balance two laws with
    different rest stresses (``mu I`` for neo-Hookean). In an incompressible body a law is defined
    up to a term ``-c (J - 1)``, which only shifts the pressure by ``c``; the second law gets it
    with ``c`` the difference of the two rest stresses (stress ``-c J F^-T``, tangent
    ``-c d2J/dF dF``), so that both are balanced by the first's rest pressure and the motion is the
    same as with a pressure jump of ``c``. Points sampled after the solve come without their
    elements (``cells`` None and F not one per element): they get the first law's stress (the truth
    runs sample only markers, which lie in the gel)."""

    first: Material
    second: Material
    second_cells: np.ndarray

    def __post_init__(self):
        # the second law's rest stress minus the first's (class docstring), with isochoric
        # invariants and without
        shift = {
            iso: _reference_stress_kpa(self.second, iso) - _reference_stress_kpa(self.first, iso)
            for iso in (False, True)
        }
        object.__setattr__(self, "_rest_stress_shift_kpa", shift)

    def rest_stress_shift_kpa(self, isochoric: bool) -> float:
        """The second law's rest stress minus the first's (class docstring), evaluated once."""
        return self._rest_stress_shift_kpa[isochoric]  # type: ignore[attr-defined]  # set in __post_init__

    def stress_and_tangent(
        self, F: np.ndarray, isochoric: bool, tangent: bool = True, cells=None, load: float = 0.0
    ):
        P1, A1 = self.first.stress_and_tangent(F, isochoric, tangent, cells, load)
        if cells is None and F.shape[0] != self.second_cells.size:
            return P1, A1
        mask = self.second_cells[slice(None) if cells is None else cells]
        if not mask.any():
            return P1, A1
        P2, A2 = self.second.stress_and_tangent(F, isochoric, tangent, cells, load)
        shift = self.rest_stress_shift_kpa(isochoric)
        if shift != 0.0:
            J, H = determinant_and_inverse_transpose(F)
            P2 = P2 - shift * J[..., None, None] * H
            A2 = A2 - shift * jacobian_second_derivative(J, H) if tangent else None  # type: ignore[operator]  # A2 set when tangent
        pick = mask.reshape(mask.shape + (1,) * (F.ndim - 1))
        P = np.where(pick, P2, P1)
        return P, (np.where(pick[..., None, None], A2, A1) if tangent else None)  # type: ignore[arg-type]  # A1, A2 set when tangent


@dataclass(frozen=True)
class FixedFace:
    """The base condition of a truth run: its ``boundary`` held fixed (the plane itself, or the far
    face of the pad the tube stands on)."""

    boundary: str = "base"

    def conditions(self) -> list:
        return [Fixed(self.boundary)]


@dataclass(frozen=True)
class SpringBed:
    """The base condition of a coverage case (:func:`draw_compliance_case`): the base plane on a
    bed of springs of ``stiffness_kpa_per_mm`` per unit area, normal and tangential alike."""

    stiffness_kpa_per_mm: float
    boundary: str = "base"

    def conditions(self) -> list:
        return [Spring(self.boundary, self.stiffness_kpa_per_mm)]


@dataclass(frozen=True)
class TruthMeshes:
    """The truth's discretisation: ``fixed`` the body alone (its ``base`` boundary the base plane),
    ``padded`` the body standing on a pad that occupies ``base_z_mm <= z <= base_z_mm + pad_mm``
    (its ``base`` boundary the pad's far face); both tagged like the stage's mesh."""

    fixed: MeshTet2
    padded: MeshTet2
    base_z_mm: float
    pad_mm: float

    def pad_cells(self) -> np.ndarray:
        """Elements of the padded mesh lying in the pad (every vertex at or above
        the base plane)."""
        z = self.padded.p[2, self.padded.t[:4]]
        return np.all(z >= self.base_z_mm - 1e-9, axis=0)


@dataclass(frozen=True)
class Tissue:
    """The tissue of a truth run: the gel's law and what its base rests on."""

    shear_modulus_kpa: float
    #: Demiray exponent b; 0 is the neo-Hookean gel
    stiffening_b: float = 0.0
    #: None: the base plane fixed; a number: the tube on a pad of this shear modulus
    pad_shear_modulus_kpa: float | None = None
    #: a number: the base plane on a bed of springs of this stiffness (coverage cases)
    spring_bed_kpa_per_mm: float | None = None

    @property
    def kinematics_free_of_modulus(self) -> bool:
        """Neo-Hookean and fixed: under the drive alone the markers' motion does not depend on mu
        (stress scales with it), so one run serves every seed."""
        return (
            self.stiffening_b == 0.0
            and self.pad_shear_modulus_kpa is None
            and self.spring_bed_kpa_per_mm is None
        )

    def base(self) -> FixedFace | SpringBed:
        """What the base plane (or the pad's far face) rests on."""
        return (
            FixedFace()
            if self.spring_bed_kpa_per_mm is None
            else SpringBed(self.spring_bed_kpa_per_mm)
        )

    def gel(self) -> Material:
        if self.stiffening_b > 0:
            return ExponentialGel(self.shear_modulus_kpa, self.stiffening_b)
        return NeoHookean(self.shear_modulus_kpa)

    def mesh_and_material(self, meshes: TruthMeshes) -> tuple[MeshTet2, Material]:
        if self.pad_shear_modulus_kpa is None:
            return meshes.fixed, self.gel()
        return meshes.padded, TwoRegions(
            self.gel(), NeoHookean(self.pad_shear_modulus_kpa), meshes.pad_cells()
        )


@dataclass(frozen=True)
class Clock:
    """The marker camera's clock: a frame showing the true time t is stamped
    ``(1 + drift) t + offset_s``."""

    offset_s: float = 0.0
    drift: float = 0.0

    def true_time_s(self, stamp_s: np.ndarray) -> np.ndarray:
        return (np.asarray(stamp_s, dtype=float) - self.offset_s) / (1.0 + self.drift)

    def mean_delay_s(self, stamp_s: np.ndarray) -> float:
        return float(np.mean(stamp_s - self.true_time_s(stamp_s)))


@dataclass(frozen=True)
class MarkerCamera:
    """The marker camera as it really is, behind the orthographic calibration of cameras.yaml.

    The calibration maps a phantom point to the pixel ``p0`` (scale ``s`` mm/px, right on the
    target plane). The real camera is a pinhole at working distance ``D`` from that plane, looking
    along ``-depth_axis``, with its optical axis through ``axis_point_mm`` (pixel ``c``), rolled by
    ``roll_rad`` about that axis. A point lying ``d`` nearer the lens than the target images at

        p = c + R(roll) D / (D - d) (p0 - c)

    (similar triangles); ``working_distance_mm=None`` is a telecentric lens (D -> infinity)."""

    calibrated: Camera
    depth_axis: str
    axis_point_mm: tuple[float, float, float]
    working_distance_mm: float | None = None
    target_depth_mm: float = 0.0
    roll_rad: float = 0.0

    @property
    def name(self) -> str:
        return self.calibrated.name

    def nearer_mm(self, position_mm: np.ndarray) -> np.ndarray:
        """How much nearer the lens than the target plane each point lies (mm)."""
        sign = 1.0 if self.depth_axis[0] == "+" else -1.0
        return sign * (
            np.asarray(position_mm, dtype=float)[..., AXES.index(self.depth_axis[1])]
            - self.target_depth_mm
        )

    def mm_to_pixels(self, position_mm: np.ndarray) -> np.ndarray:
        centre = self.calibrated.mm_to_pixels(np.asarray(self.axis_point_mm, dtype=float))
        offset = self.calibrated.mm_to_pixels(position_mm) - centre
        if self.working_distance_mm is not None:
            distance = self.working_distance_mm
            offset = offset * (distance / (distance - self.nearer_mm(position_mm)))[..., None]
        c, s = np.cos(self.roll_rad), np.sin(self.roll_rad)
        return centre + offset @ np.array([[c, s], [-s, c]])


def bead_play(position_mm: np.ndarray, play_mm: float) -> np.ndarray:
    """A bead in a socket of half-width ``play_mm`` per axis, dragged by the tissue point
    ``position_mm`` (n, 3): the backlash (play) operator, b_k = x_k + clip(b_(k-1) - x_k, -play,
    play), b_0 = x_0 (Krasnosel'skii & Pokrovskii 1989, the play hysteron)."""
    bead = np.empty_like(position_mm)
    bead[0] = position_mm[0]
    for k in range(1, len(position_mm)):
        bead[k] = position_mm[k] + np.clip(bead[k - 1] - position_mm[k], -play_mm, play_mm)
    return bead


@dataclass(frozen=True)
class HiddenEffect:
    """One seeded case: its kind, the tissue, and how the marker camera records it."""

    seed: int
    kind: str
    tissue: Tissue
    clock: Clock = Clock()
    #: pinhole working distance (mm) and scale error at the markers' rest depth (camera_scale)
    pinhole: tuple[float, float] | None = None
    roll_deg: float = 0.0
    #: (marker, play in mm) of a bead that slips (marker_slip)
    slip: tuple[int, float] | None = None
    #: the magnitude in the candidate's terms, or the effect's own (module docstring); 0 for none
    truth_value: float = 0.0
    truth_units: str = ""
    details: dict[str, float] = field(default_factory=dict)


def _signed(rng: np.random.Generator, low: float, high: float) -> float:
    return float(rng.uniform(low, high) * rng.choice([-1.0, 1.0]))


def draw_effect(seed: int, frames_s: np.ndarray, pad_mm: float) -> HiddenEffect:
    """The hidden effect of ``seed``: kind ``KINDS[seed % len(KINDS)]``, magnitudes from the ranges
    of the module docstring (``frames_s``: the camera's frame stamps, for the clock's mean delay;
    ``pad_mm``: the pad's thickness, for its shear modulus)."""
    kind = KINDS[seed % len(KINDS)]
    rng = np.random.default_rng([seed, 18])
    mu = float(rng.uniform(25.0, 50.0))
    if kind == "base_compliance":
        compliance = float(rng.uniform(4.0, 15.0))
        pad = mu * pad_mm / compliance
        return HiddenEffect(
            seed,
            kind,
            Tissue(mu, pad_shear_modulus_kpa=pad),
            truth_value=compliance,
            truth_units="mm",
            details={"pad_shear_modulus_kpa": pad, "pad_mm": pad_mm},
        )
    if kind == "material_stiffening":
        b = float(rng.uniform(2.0, 4.0))
        return HiddenEffect(
            seed,
            kind,
            Tissue(mu, stiffening_b=b),
            truth_value=b / 2,
            truth_units="1",
            details={"demiray_b": b},
        )
    tissue = Tissue(mu)
    if kind == "marker_time_offset":
        clock = Clock(_signed(rng, 0.008, 0.025), _signed(rng, 5e-4, 2e-3))
        spread = abs(clock.drift) * float(frames_s[-1] - frames_s[0]) / (1.0 + clock.drift)
        return HiddenEffect(
            seed,
            kind,
            tissue,
            clock=clock,
            truth_value=clock.mean_delay_s(frames_s),
            truth_units="s",
            details={"offset_s": clock.offset_s, "drift": clock.drift, "delay_spread_s": spread},
        )
    if kind == "camera_scale":
        scale_error, distance = _signed(rng, 0.03, 0.08), float(rng.uniform(400.0, 1000.0))
        return HiddenEffect(
            seed,
            kind,
            tissue,
            pinhole=(distance, scale_error),
            truth_value=scale_error,
            truth_units="1",
            details={"working_distance_mm": distance},
        )
    if kind == "camera_roll":
        roll = _signed(rng, 1.0, 3.0)
        return HiddenEffect(seed, kind, tissue, roll_deg=roll, truth_value=roll, truth_units="deg")
    if kind == "marker_slip":
        marker, play = int(rng.integers(1, 4)), float(rng.uniform(0.2, 0.6))
        return HiddenEffect(
            seed,
            kind,
            tissue,
            slip=(marker, play),
            truth_value=play,
            truth_units="mm",
            details={"marker": marker},
        )
    return HiddenEffect(seed, kind, tissue)


def draw_compliance_case(seed: int) -> HiddenEffect:
    """A coverage case of the compliance interval: the gel's shear modulus drawn in
    25-50 kPa and its base plane on a spring bed whose compliance c = mu / k is drawn in 1.5-6 mm,
    or, every fourth seed, fixed (c = 0, a clean case). The spring bed is the candidate's physics
    on purpose: a coverage study needs the truth in the parameter's own terms; the model error it
    tests comes from the rest (the stage's mesh and geometry, the camera, the fitted drive)."""
    rng = np.random.default_rng([seed, 20])
    mu = float(rng.uniform(25.0, 50.0))
    if seed % 4 == 0:
        return HiddenEffect(seed, "none", Tissue(mu), truth_value=0.0, truth_units="mm")
    compliance = float(rng.uniform(1.5, 6.0))
    return HiddenEffect(
        seed,
        "base_compliance",
        Tissue(mu, spring_bed_kpa_per_mm=mu / compliance),
        truth_value=compliance,
        truth_units="mm",
        details={"spring_bed_kpa_per_mm": mu / compliance},
    )


@dataclass(frozen=True)
class TissueMotion:
    """Where the markers of one case really went: reference positions (mm) and the displacement
    (n_markers, 3) as a periodic function of the true time."""

    marker_ids: tuple[int, ...]
    reference_mm: dict[int, np.ndarray]
    displacement: CubicSpline
    period_s: float

    def positions_mm(self, marker: int, time_s: np.ndarray) -> np.ndarray:
        """(n, 3) positions of a marker at true times (any, taken modulo the period)."""
        index = self.marker_ids.index(marker)
        return (
            self.reference_mm[marker] + self.displacement(np.mod(time_s, self.period_s))[:, index]
        )


def tissue_motion(
    meshes: TruthMeshes,
    truth: dict[str, Any],
    tissue: Tissue,
    case: str,
    options: Options = Options(progress=False),
) -> TissueMotion:
    """One cycle of the truth FE model of ``tissue`` under the truth apex motion of ``case``."""
    mesh, material = tissue.mesh_and_material(meshes)
    references = truth_marker_references(mesh, truth)
    run = simulate_cycle(
        mesh,
        material,
        truth_motion_table(truth, case),
        tissue.base(),  # type: ignore[arg-type]  # duck-typed base
        references,
        TRUTH_STEP_S,
        options,
    )
    period = float(run.time_s[-1] - run.time_s[0])
    displacement = run.marker_displacement_mm.copy()
    displacement[-1] = displacement[0]  # the cycle closes: the rest state again
    return TissueMotion(
        run.marker_ids,
        references,
        CubicSpline(run.time_s - run.time_s[0], displacement, axis=0, bc_type="periodic"),
        period,
    )


def marker_camera(
    effect: HiddenEffect, calibrated: Camera, depth_axis: str, references: dict[int, np.ndarray]
) -> MarkerCamera:
    """The effect's marker camera, its optical axis through the markers' centroid at rest."""
    centroid = cast(
        tuple[float, float, float],
        tuple(float(c) for c in np.mean(list(references.values()), axis=0)),
    )
    plain = MarkerCamera(calibrated, depth_axis, centroid, roll_rad=np.deg2rad(effect.roll_deg))
    if effect.pinhole is None:
        return plain
    distance, scale_error = effect.pinhole
    nearer = distance * scale_error / (1.0 + scale_error)  # D / (D - d) = 1 + scale error
    rest_depth = float(np.mean(plain.nearer_mm(np.array(list(references.values())))))
    sign = 1.0 if depth_axis[0] == "+" else -1.0
    return MarkerCamera(
        calibrated, depth_axis, centroid, distance, sign * (rest_depth - nearer), plain.roll_rad
    )


def seen_positions(
    effect: HiddenEffect, motion: TissueMotion, frames_s: np.ndarray
) -> dict[int, np.ndarray]:
    """Positions (n_frames, 3) of the surface markers as the marker camera's frames show them:
    at the true times of its clock, the slipping bead through its play."""
    true_s = effect.clock.true_time_s(frames_s)
    positions = {marker: motion.positions_mm(marker, true_s) for marker in motion.marker_ids}
    if effect.slip is not None:
        marker, play = effect.slip
        positions[marker] = bead_play(positions[marker], play)
    return positions


def effect_series_noise_sds(
    truth: dict[str, Any],
    effect: HiddenEffect,
    motions: dict[str, TissueMotion],
    clean: dict[str, TissueMotion],
) -> list[np.ndarray]:
    """How far the effect moves the marker camera's noise-free pixels from those of no effect
    (``clean``: the cases' fixed-base neo-Hookean runs), one series per case, marker and image
    axis over the frames, each series' mean removed (the stage fits one offset a series), in units
    of the tracker's pixel noise."""
    frames = frame_times(truth["cameras"], float(truth["apex_motion"]["period_s"]))
    spec = truth["truth_run"]["markers"]
    calibrated = rig_from_truth(truth["cameras"])[spec["camera"]]
    nothing = HiddenEffect(effect.seed, "none", effect.tissue)
    noise_px = float(truth["cameras"]["pixel_noise_px"])
    series = []
    for case, motion in motions.items():
        seen = marker_camera(effect, calibrated, spec["depth_axis"], motion.reference_mm)
        plain = marker_camera(nothing, calibrated, spec["depth_axis"], clean[case].reference_mm)
        with_effect, without = (
            seen_positions(effect, motion, frames),
            seen_positions(nothing, clean[case], frames),
        )
        for marker in motion.marker_ids:
            difference = seen.mm_to_pixels(with_effect[marker]) - plain.mm_to_pixels(
                without[marker]
            )
            series += list(((difference - difference.mean(axis=0)) / noise_px).T)
    return series


def effect_size_noise_sds(series: list[np.ndarray]) -> float:
    """The RMS of :func:`effect_series_noise_sds` over every series and frame, noise SDs. Below the
    noise an effect cannot be told from none."""
    return float(np.sqrt(np.mean(np.concatenate(series) ** 2)))


def write_case(
    folder: Path, truth: dict[str, Any], effect: HiddenEffect, motions: dict[str, TissueMotion]
) -> list[Path]:
    """Write ``markers/cameras.yaml`` (the calibration as the lab believes it) and
    ``markers/case_<X>.csv`` of every case under ``folder``: the apex marker from the truth drive
    through the calibrated apex and side cameras, markers 1-3 through the effect's marker camera,
    with the tracker's noise, drops and outliers (seeded by ``effect.seed`` and the case)."""
    cameras, motion_spec = truth["cameras"], truth["apex_motion"]
    plane = truth["apex_plane"]
    spec = truth["truth_run"]["markers"]
    frames = frame_times(cameras, float(motion_spec["period_s"]))
    written = [Path(folder) / "markers" / "cameras.yaml"]
    write_cameras_yaml(written[0], cameras, plane)
    for index, case in enumerate(sorted(motion_spec["cases"])):
        motion = motions[case]
        rig = rig_from_truth(cameras)
        rig[spec["camera"]] = marker_camera(  # type: ignore[assignment]  # duck-typed camera
            effect, rig[spec["camera"]], spec["depth_axis"], motion.reference_mm
        )
        positions = seen_positions(effect, motion, frames)
        drive = TruthApexMotion.from_truth(motion_spec, case)
        positions[int(motion_spec["apex_marker"])] = drive.apex_marker_position_mm(
            frames, plane["centre_mm"], plane["radius_mm"]
        )
        path = Path(folder) / "markers" / f"case_{case}.csv"
        write_tracks_csv(
            path,
            render_tracks(
                frames, positions, rig, cameras, np.random.default_rng([effect.seed, index])
            ),
        )
        written.append(path)
    return written
