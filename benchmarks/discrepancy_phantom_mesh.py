r"""Is the phantom's compliance bias the mesh? Marker motion of the truth physics on several meshes.

Run (one thread)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
        .venv/bin/python benchmarks/discrepancy_phantom_mesh.py

The shipped data's noise-only fit of the base compliance lies below the truth's mu / k
(``discrepancy:shipped`` in docs/discrepancy.md); at the truth's c the misfit sits at marker 4
(z = -60 mm, 10 mm above the driven apex plane). Hypothesis: the workflow's default mesh
(segmented shape, 5.5 mm) moves marker 4 differently from the truth run's mesh (exact shape,
``truth_run.element_size_mm``).

Every run uses the truth physics and drive of case A (neo-Hookean mu, the truth apex motion, marker
references ray-cast from the truth's seen coordinates onto each mesh, steps of ``--step-s``), on:
``default`` (results/mesh/phantom.h5), ``segmented_fine`` (the same segmentation meshed at
``--fine-mm``), ``truth`` (the exact shape at the truth run's element size) and ``truth_fine`` (the
exact shape at ``--fine-mm``); each at c = mu / k (the truth's support), those of ``--fixed-base``
also with the base fixed. ``default_fitted_drive`` is the default mesh driven by the workflow's
fitted apex motion (results/motion/case_A.h5) instead of the truth's: the drive's share.
Printed per marker and component (v, w, the ones the top camera sees): the offset-free RMS
difference from the ``truth`` mesh over the cycle and the difference at the step of peak |w|, in
camera-noise SDs (pixel noise x scale), the largest difference over the cycle in % of the
component's peak (the paper's 2 % grid-independence criterion; ``--meshes truth truth_fine`` is the
truth run's own convergence), and the change that the base support makes on each mesh (what the
compliance fit sees). Every run bonds the apex face as the truth run does
(``truth_run.apex_stiffness_kpa_per_mm``), or through a compliant layer of ``--apex-stiffness K``
kPa/mm, or rigidly (``--apex-stiffness rigid``: the rigid bond's rim singularity inverts a rim
element of the exact shape at 4.5 and 4.0 mm, whatever the step). Writes
``results/benchmarks/discrepancy_phantom_mesh.json``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--fine-mm", type=float, default=4.0, help="element size of the finer meshes"
    )
    parser.add_argument("--step-s", type=float, default=0.05)
    parser.add_argument(
        "--apex-stiffness",
        default="truth",
        help=(
            "apex bond of every run: a compliant bond's k (kPa/mm), 'rigid', or 'truth' (the truth "
            "run's, the default)"
        ),
    )
    parser.add_argument(
        "--meshes",
        nargs="*",
        default=["default", "truth", "default_fitted_drive", "segmented_fine"],
    )
    parser.add_argument(
        "--fixed-base",
        nargs="*",
        default=["default", "truth"],
        help="meshes also run with the base fixed",
    )
    parser.add_argument(
        "--cache", type=Path, default=ROOT / "results" / "benchmarks" / "discrepancy_phantom_mesh"
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=ROOT / "results" / "benchmarks" / "discrepancy_phantom_mesh.json",
    )
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = "1"

    import numpy as np
    import yaml

    from cardiocal.fe import NeoHookean, Options
    from cardiocal.io import Meta, write_json
    from cardiocal.mesh import load_phantom_mesh
    from cardiocal.mesh.stage import run_build_mesh
    from cardiocal.motion import read_apex_motion
    from cardiocal.phantom.drive import BaseSupport
    from cardiocal.phantom.simulate import simulate_cycle
    from cardiocal.synth.truth_run import truth_marker_references, truth_mesh, truth_motion_table

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    settings = truth["truth_run"]
    mu, k = float(settings["shear_modulus_kpa"]), float(settings["base_stiffness_kpa_per_mm"])
    if args.apex_stiffness == "truth":
        args.apex_stiffness = settings.get("apex_stiffness_kpa_per_mm")
    args.apex_stiffness = (
        None if args.apex_stiffness in (None, "rigid") else float(args.apex_stiffness)
    )
    noise_mm = float(truth["cameras"]["pixel_noise_px"]) * float(
        truth["cameras"]["rig"][settings["markers"]["camera"]]["scale_mm_per_px"]
    )
    args.cache.mkdir(parents=True, exist_ok=True)

    def cached(name: str) -> str:
        """The cache's stem of a mesh: the exact-shape and fine meshes carry their element size (a
        run at another ``--fine-mm`` or ``truth_run.element_size_mm`` must not reuse them)."""
        if name == "truth":
            return f"truth_{float(settings['element_size_mm']):g}mm"
        return f"{name}_{args.fine_mm:g}mm" if name.endswith("_fine") else name

    def mesh_of(name: str):
        path = args.cache / f"{cached(name)}.h5"
        if name in ("default", "default_fitted_drive"):
            return load_phantom_mesh(ROOT / "results" / "mesh" / "phantom.h5")[0]
        if not path.exists():
            if name == "segmented_fine":
                surface = {
                    **config["mesh"]["surface"],
                    **config["mesh"]["presets"]["default"],
                    "element_size_mm": args.fine_mm,
                }
                run_build_mesh(
                    "segmentation",
                    ROOT / "results" / "mesh" / "level.nii.gz",
                    path,
                    args.cache / f"{cached(name)}.vtu",
                    args.cache / f"{cached(name)}.csv",
                    surface,
                    {},
                    {},
                )
            else:
                truth_mesh(
                    truth,
                    float(settings["element_size_mm"]) if name == "truth" else args.fine_mm,
                    path=path,
                )
        return load_phantom_mesh(path)[0]

    truth_drive = truth_motion_table(truth, "A")
    runs, report = (
        {},
        {
            "noise_sd_mm": noise_mm,
            "compliance_mm": mu / k,
            "step_s": args.step_s,
            "fine_mm": args.fine_mm,
            "meshes": {},
        },
    )
    for name in args.meshes:
        mesh = mesh_of(name)
        references = truth_marker_references(mesh, truth)
        entry = {
            "elements": int(mesh.t.shape[1]),
            "references_mm": {str(m): references[m].tolist() for m in sorted(references)},
        }
        for label, base in (("elastic_base", BaseSupport(k)), ("fixed_base", BaseSupport()))[
            : 2 if name in args.fixed_base else 1
        ]:
            bond = "" if args.apex_stiffness is None else f"_apex{args.apex_stiffness:g}"
            stored = (
                args.cache / f"{cached(name)}_{label}_step{args.step_s:g}{bond}.npz"
            )  # a finished run is not repeated
            if not stored.exists():
                start = time.process_time()
                motion = (
                    read_apex_motion(ROOT / "results" / "motion" / "case_A.h5")
                    if name == "default_fitted_drive"
                    else truth_drive
                )
                run = simulate_cycle(
                    mesh,
                    NeoHookean(mu),
                    motion,
                    base,
                    references,
                    args.step_s,
                    Options(progress=False),
                    apex_stiffness_kpa_per_mm=args.apex_stiffness,
                )
                np.savez(
                    stored,
                    time_s=run.time_s,
                    marker_ids=np.array(run.marker_ids),
                    displacement_mm=run.marker_displacement_mm,
                    cpu_s=time.process_time() - start,
                )
            with np.load(stored) as saved:
                runs[name, label] = saved["displacement_mm"]
                entry[f"{label}_cpu_s"] = float(saved["cpu_s"])
                entry["time_s"], entry["marker_ids"] = (
                    saved["time_s"].tolist(),
                    saved["marker_ids"].tolist(),
                )
            print(
                (
                    f"{name:15s} {label:12s} {entry['elements']:6d} tets, "
                    f"{entry[f'{label}_cpu_s']:.0f} CPU s"
                ),
                flush=True,
            )
        report["meshes"][name] = entry
    ids = report["meshes"][args.meshes[0]]["marker_ids"]
    peak = (
        int(np.argmax(np.abs(runs["truth", "elastic_base"][:, 0, 2])))
        if ("truth", "elastic_base") in runs
        else None
    )
    print(
        f"\nvs the truth mesh, in noise SDs ({noise_mm:.2f} mm): offset-free RMS over the cycle / "
        f"difference at peak |w| (step {peak})"
    )
    comparison = {}
    for name in args.meshes:
        for label in ("elastic_base", "fixed_base")[: 2 if name in args.fixed_base else 1]:
            rows = {}
            for i, marker in enumerate(ids):
                for component, axis in (("v", 1), ("w", 2)):
                    track = runs[name, label][:, i, axis]
                    row = {}
                    if name in args.fixed_base:
                        row["support_effect_rms"] = float(
                            np.sqrt(
                                np.mean(
                                    (
                                        (
                                            runs[name, "elastic_base"][:, i, axis]
                                            - runs[name, "fixed_base"][:, i, axis]
                                        )
                                        / noise_mm
                                    )
                                    ** 2
                                )
                            )
                        )
                    if ("truth", label) in runs:
                        reference = runs["truth", label][:, i, axis]
                        difference = (track - reference) / noise_mm
                        row.update(
                            rms=float(np.sqrt(np.mean((difference - difference.mean()) ** 2))),
                            at_peak=float(difference[peak] - difference.mean()),
                        )
                        # the paper's grid-independence measure: largest difference over the cycle,
                        # % of the marker's peak
                        row["max_percent_of_peak"] = float(
                            100 * np.max(np.abs(track - reference)) / np.max(np.abs(reference))
                        )
                    rows[f"marker{marker} {component}"] = row
            comparison[f"{name}/{label}"] = rows
            line = "  ".join(
                f"{key} {r.get('rms', float('nan')):.2f}/{r.get('at_peak', float('nan')):+.2f}"
                for key, r in rows.items()
            )
            print(f"{name:15s} {label:12s} {line}")
    print(
        "\nlargest difference from the truth mesh over the cycle, % of each marker component's "
        "peak (Zhu 2014's 2 % criterion)"
    )
    for key, rows in comparison.items():
        if any("max_percent_of_peak" in r for r in rows.values()):
            print(
                f"{key:28s} "
                + "  ".join(
                    f"{name} {r['max_percent_of_peak']:.2f}"
                    for name, r in rows.items()
                    if "max_percent_of_peak" in r
                )
            )
    print("\nwhat the base support changes (elastic - fixed), RMS in noise SDs")
    for name in args.fixed_base:
        rows = comparison[f"{name}/elastic_base"]
        print(
            f"{name:15s} "
            + "  ".join(f"{key} {r['support_effect_rms']:.2f}" for key, r in rows.items())
        )
    report["comparison"] = comparison
    report["peak_step"] = peak
    write_json(
        args.output,
        report,
        Meta(
            params={
                key: str(value) if isinstance(value, Path) else value
                for key, value in vars(args).items()
            }
        ),
    )


if __name__ == "__main__":
    main()
