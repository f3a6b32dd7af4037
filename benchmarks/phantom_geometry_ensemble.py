r"""How far the segmentation's settings move the phantom's base compliance.

Run after ``make run`` (it reads the shipped stack, the fitted apex motion and the screened markers
from ``results/``)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/phantom_geometry_ensemble.py --jobs 2

The model mesh is the segmented MRI, so its error is the segmentation's. Each
variant changes one setting the segmentation could defensibly take: the threshold (Otsu's instead
of the half-maximum, or the half-maximum moved by +-5 and +-10 % of the gel-water contrast, which
is where partial-volume voxels put the edge), the in-plane smoothing (the paper's 1.4 mm, or none),
the in-plane opening (none). Every variant is segmented, meshed with the workflow's preset and
fitted with ``base_compliance`` alone, on the FE (``analyse_on_fe``, the stage's own settings).
Printed and written per variant: the body volume, the driven apex face's area, the compliance with
its noise-only and witness (model-error) standard errors and 95 % interval, where each case's
baseline cycle has its smallest node J (``baseline_folds``: J <= 0 is an element folded between the
solver's quadrature points, :func:`cardiocal.discrepancy.phantom_fe.baseline_folds`), and whether
the interval holds the truth's mu / k (``data/truth/truth.yaml``, read here only to score). Then the
spread of the estimates over the variants (the geometry's standard deviation) against the witness SE
of the shipped settings: what an ensemble over the segmentation would add to the stated interval.

The apex bond is the configured one (``phantom_fe``; null: rigid, the paper's) or that of
``--apex-stiffness K`` kPa/mm (``rigid`` for the paper's). The rigid rim is a strain singularity
that can invert a rim element at a quadrature point and stop the cycle (config/presets/paper.yaml);
``--apex-stiffness 200``, the paper preset's bond, carries those meshes through it, though a rim
element may still fold at a node (the row's ``baseline_folds``).
Writes ``results/benchmarks/phantom_geometry_ensemble.json`` (``..._apex_K.json`` for a
compliant bond) and a figure beside it; the variants' rows are kept in ``--cache``/<bond>/<variant>.
"""

from __future__ import annotations

import argparse
import json
import os
import re
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CANDIDATE = "base_compliance"


def variants(summary: dict) -> dict[str, dict]:
    """Segmentation overrides of each variant; the threshold shifts are in the shipped
    segmentation's own image units (its half-maximum threshold and gel-water contrast,
    results/mesh/segmentation.json)."""
    threshold, contrast = float(summary["threshold"]), float(summary["contrast"])
    return {
        "shipped": {},
        "otsu threshold": {"threshold": "otsu"},
        "threshold -10 % contrast": {"threshold": threshold - 0.1 * contrast},
        "threshold -5 % contrast": {"threshold": threshold - 0.05 * contrast},
        "threshold +5 % contrast": {"threshold": threshold + 0.05 * contrast},
        "threshold +10 % contrast": {"threshold": threshold + 0.1 * contrast},
        "smoothing 1.4 mm (paper)": {"gaussian_sigma_mm": [1.4, 1.4, 0.0]},
        "no smoothing": {"gaussian_sigma_mm": [0.0, 0.0, 0.0]},
        "no opening": {"opening_radius_px": 0},
    }


def slug(name: str) -> str:
    """A variant's cache folder name: its name in lower-case letters, digits and underscores
    (signs spelt out: ``threshold -10 % contrast`` -> ``threshold_minus_10_contrast``)."""
    return re.sub(
        r"[^a-z0-9]+", "_", name.lower().replace("+", " plus ").replace("-", " minus ")
    ).strip("_")


def apex_area_mm2(mesh) -> float:
    """Area (mm^2) of the mesh's driven apex face, on its curved P2 facets."""
    import numpy as np
    from skfem import Functional

    from cardiocal.fe.facets import facet_basis

    return float(
        Functional(lambda w: np.ones_like(w.x[0])).assemble(
            facet_basis(mesh, mesh.boundaries["apex"])
        )
    )


def run_variant(name: str, overrides: dict, folder: Path, apex_stiffness: float | None) -> dict:
    """Segment, mesh and fit one variant (one thread) with the apex bond rigid (None) or compliant
    of ``apex_stiffness`` kPa/mm; a finished variant's row is kept in its folder (``row.json``)
    and not fitted again while its settings and the config's mesh settings are the same."""
    import yaml

    mesh_config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["mesh"]
    mesh_settings = {**mesh_config["surface"], **mesh_config["presets"][mesh_config["preset"]]}
    row_path = folder / "row.json"
    if row_path.exists():
        kept = json.loads(row_path.read_text())
        same = (
            kept["variant"],
            kept["segmentation_overrides"],
            kept.get("apex_stiffness_kpa_per_mm"),
            kept.get("mesh_settings"),
        )
        if same == (name, overrides, apex_stiffness, mesh_settings):
            return kept
    from cardiocal.errors import CardiocalError

    try:
        row = fit_variant(name, overrides, folder, apex_stiffness)
    except CardiocalError as error:  # a segmentation or mesh the stages refuse is a result too
        row = {"variant": name, "segmentation_overrides": overrides, "failed": str(error)}
    row["apex_stiffness_kpa_per_mm"] = apex_stiffness
    row["mesh_settings"] = mesh_settings
    row_path.write_text(json.dumps(row))
    return row


def fit_variant(name: str, overrides: dict, folder: Path, apex_stiffness: float | None) -> dict:
    """Segment, mesh and fit one variant (:func:`run_variant`)."""
    import time

    import yaml

    from cardiocal.discrepancy.phantom import analysis_settings, phantom_candidates
    from cardiocal.discrepancy.phantom_fe import RefineSettings, analyse_on_fe, case_model, fe_runs
    from cardiocal.errors import CardiocalError
    from cardiocal.mesh import load_phantom_mesh
    from cardiocal.mesh.stage import run_build_mesh, run_segment_mri
    from cardiocal.motion import read_apex_motion
    from cardiocal.phantom.marker_store import read_screened_markers
    from cardiocal.phantom.stage import PhantomSettings

    started = time.perf_counter()
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    stack = Path(config["data_dir"]) / config["mri"]["stack"]
    stack = stack if stack.is_absolute() else ROOT / stack
    folder.mkdir(parents=True, exist_ok=True)
    mesh_config = config["mesh"]
    section = {**mesh_config["segmentation"], **overrides}
    summary = run_segment_mri(
        stack,
        folder / "mask.nii.gz",
        folder / "level.nii.gz",
        folder / "segmentation.json",
        section,
        {"segmentation": section},
    )
    surface = {**mesh_config["surface"], **mesh_config["presets"][mesh_config["preset"]]}
    run_build_mesh(
        "segmentation",
        folder / "level.nii.gz",
        folder / "mesh.h5",
        folder / "mesh.vtu",
        folder / "quality.csv",
        surface,
        {},
        {},
    )
    mesh, _ = load_phantom_mesh(folder / "mesh.h5")
    fe = PhantomSettings.from_params(
        {**config["phantom_fe"], "apex_attachment_stiffness_kpa_per_mm": apex_stiffness},
        config["motion"]["apex_marker"],
    )
    stage = config["discrepancy_phantom"]
    models, measured = {}, {}
    for case in config["cases"]:
        screened = read_screened_markers(ROOT / "results" / "markers" / f"case_{case}.h5")
        models[case], measured[case] = case_model(
            mesh,
            read_apex_motion(ROOT / "results" / "motion" / f"case_{case}.h5"),
            screened,
            fe,
            float(stage["time_step_s"]),
        )
    geometry = {
        "variant": name,
        "segmentation_overrides": overrides,
        "threshold": summary["threshold"],
        "body_volume_ml": summary["body_volume_ml"],
        "apex_area_mm2": apex_area_mm2(mesh),
        "tetrahedra": int(mesh.t.shape[1]),
    }
    try:
        analysis, _ = analyse_on_fe(
            models,
            measured,
            phantom_candidates([CANDIDATE]),
            analysis_settings(stage),
            RefineSettings.from_config(stage["fe_runs"]),
            workers=1,
        )
    except CardiocalError as error:  # a mesh the FE cannot take through the cycle is a result too
        return {**geometry, "failed": str(error), "wall_s": time.perf_counter() - started}
    payload = analysis.as_dict()
    row = next(r for r in payload["ranking"] if r["name"] == CANDIDATE)
    parameter = row["parameters"][0]
    return {
        **geometry,
        "verdict": payload["verdict"],
        "compliance_mm": parameter["value"],
        "noise_standard_error_mm": parameter["standard_error"],
        "witness_standard_error_mm": parameter["model_error_standard_error"],
        "ci95_mm": parameter["ci95"],
        "baseline_heldout_rmse": payload["baseline_heldout_rmse"],
        "baseline_folds": fe_runs(models)["baseline_folds"],
        "wall_s": time.perf_counter() - started,
    }


def min_node_jacobian(row: dict) -> float:
    """The smallest node J of the variant's baseline cycles over the cases (NaN for a row without
    it)."""
    folds = row.get("baseline_folds") or {}
    return min((case["min_node_jacobian"] for case in folds.values()), default=float("nan"))


def plot(path: Path, rows: list[dict], truth_mm: float, apex_stiffness: float | None) -> None:
    """Each variant's compliance with its noise-only and stated 95 % intervals against the truth;
    a variant whose baseline cycle folds an element at a node (J <= 0) says so in its label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cardiocal.io import atomic_path

    fig, ax = plt.subplots(figsize=(8.0, 0.45 * len(rows) + 1.4))
    for i, row in enumerate(rows):
        low, high = row["ci95_mm"]
        ax.plot([low, high], [i, i], color="0.4", lw=2)
        ax.errorbar(
            row["compliance_mm"],
            i,
            xerr=1.96 * row["noise_standard_error_mm"],
            fmt="o",
            color="C0",
            capsize=3,
        )
    ax.axvline(truth_mm, color="C3", ls="--", label=f"truth mu / k = {truth_mm:.3f} mm")
    labels = [
        (
            f"{r['variant']} (apex {r['apex_area_mm2']:.0f} "
            f"mm$^2${'; folds' if min_node_jacobian(r) <= 0 else ''})"
        )
        for r in rows
    ]
    ax.set_yticks(range(len(rows)), labels)
    ax.set_xlabel("base compliance (mm)")
    bond = (
        "rigid apex bond"
        if apex_stiffness is None
        else f"compliant apex bond, k = {apex_stiffness:g} kPa/mm"
    )
    fig.suptitle(
        f"{bond}; dot: noise-only 95 %, grey: stated 95 % (markers as witnesses)", fontsize=9
    )
    ax.set_ylim(len(rows) - 0.5, -0.8)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--jobs", type=int, default=1, help="variants fitted at once (one thread each)"
    )
    parser.add_argument(
        "--apex-stiffness",
        default="config",
        help=(
            "compliant apex bond k in kPa/mm, or 'rigid' (default: "
            "phantom_fe.apex_attachment_stiffness_kpa_per_mm, null = rigid)"
        ),
    )
    parser.add_argument(
        "--cache",
        type=Path,
        default=ROOT / "results" / "benchmarks" / "phantom_geometry_ensemble",
        help="a folder per bond and variant",
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=None,
        help="default: results/benchmarks/phantom_geometry_ensemble[_apex_K].json",
    )
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"

    import numpy as np
    import yaml

    from cardiocal.io import Meta, write_json

    if args.apex_stiffness == "config":
        apex_stiffness = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())[
            "phantom_fe"
        ].get("apex_attachment_stiffness_kpa_per_mm")
    else:
        apex_stiffness = None if args.apex_stiffness == "rigid" else float(args.apex_stiffness)
    bond = "rigid" if apex_stiffness is None else f"apex_{apex_stiffness:g}"
    output = args.output or ROOT / "results" / "benchmarks" / (
        "phantom_geometry_ensemble.json"
        if apex_stiffness is None
        else f"phantom_geometry_ensemble_{bond}.json"
    )
    summary = json.loads((ROOT / "results" / "mesh" / "segmentation.json").read_text())
    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())["truth_run"]
    truth_mm = float(truth["shear_modulus_kpa"]) / float(truth["base_stiffness_kpa_per_mm"])
    table = variants(summary)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        jobs = [
            pool.submit(
                run_variant, name, overrides, args.cache / bond / slug(name), apex_stiffness
            )
            for name, overrides in table.items()
        ]
        rows = [job.result() for job in jobs]
    print(
        f"{'variant':28s} {'body mL':>8s} {'apex mm2':>9s} {'c mm':>6s} {'noise SE':>8s} "
        f"{'witness SE':>10s} {'95 % interval':>15s} {'min J':>6s}  truth in"
    )
    for row in [row for row in rows if "failed" in row]:
        print(
            f"{row['variant']:28s} {row.get('body_volume_ml', float('nan')):8.2f} "
            f"{row.get('apex_area_mm2', float('nan')):9.1f} failed: {row['failed']}"
        )
    fitted = [row for row in rows if "failed" not in row]
    for row in fitted:
        low, high = row["ci95_mm"]
        row["holds_truth"] = bool(low <= truth_mm <= high)
        print(
            f"{row['variant']:28s} {row['body_volume_ml']:8.2f} {row['apex_area_mm2']:9.1f} "
            f"{row['compliance_mm']:6.3f} {row['noise_standard_error_mm']:8.3f} "
            f"{row['witness_standard_error_mm']:10.3f} {low:7.2f}-{high:<7.2f} "
            f"{min_node_jacobian(row):6.2f}  {row['holds_truth']}"
        )
    estimates = np.array([row["compliance_mm"] for row in fitted])
    shipped = next(row for row in fitted if row["variant"] == "shipped")
    geometry_sd = float(np.std(estimates, ddof=1))
    summary_out = {
        "truth_compliance_mm": truth_mm,
        "geometry_sd_mm": geometry_sd,
        "estimate_range_mm": [float(estimates.min()), float(estimates.max())],
        "shipped_witness_standard_error_mm": shipped["witness_standard_error_mm"],
        "combined_standard_error_mm": float(
            np.hypot(geometry_sd, shipped["witness_standard_error_mm"])
        ),
        "intervals_holding_truth": int(sum(row["holds_truth"] for row in fitted)),
        "variants_failed": [row["variant"] for row in rows if "failed" in row],
    }
    print(
        f"geometry SD over {len(fitted)} variants {geometry_sd:.3f} mm (estimates "
        f"{estimates.min():.3f}-{estimates.max():.3f}) against the shipped witness SE "
        f"{shipped['witness_standard_error_mm']:.3f} mm; in quadrature "
        f"{summary_out['combined_standard_error_mm']:.3f} mm; intervals holding the truth "
        f"{summary_out['intervals_holding_truth']}/{len(fitted)}"
    )
    write_json(
        output,
        {"variants": rows, "summary": summary_out},
        Meta(params={"jobs": args.jobs, "apex_stiffness_kpa_per_mm": apex_stiffness}),
    )
    plot(output.with_suffix(".png"), fitted, truth_mm, apex_stiffness)
    print(f"wrote {output} and {output.with_suffix('.png')}")


if __name__ == "__main__":
    main()
