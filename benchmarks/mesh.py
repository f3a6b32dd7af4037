"""Time and peak memory of the mesh stage (segmentation, meshing), `default` and `paper` presets.

Each step runs in a fresh Python process so that its peak resident memory (``ru_maxrss``) is its
own; the step is timed inside that process (wall clock), after the imports. The meshing step also
reports the element and node counts and the cavity volumes against the truth shape's.

    .venv/bin/python benchmarks/mesh.py                    # default and paper presets
    .venv/bin/python benchmarks/mesh.py --presets default  # CI-sized only
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time
from pathlib import Path
import yaml
from cardiocal.mesh.stage import run_segment_mri, run_build_mesh
step, preset, folder = sys.argv[1], sys.argv[2], Path(sys.argv[3])
repo = Path(sys.argv[4])
config = yaml.safe_load((repo / "config" / "config.yaml").read_text())["mesh"]
start = time.perf_counter()
out = {}
if step == "segment":
    run_segment_mri(
        repo / "data/raw/mri/short_axis.nii.gz", folder / "mask.nii.gz", folder / "level.nii.gz",
        folder / "seg.json", config["segmentation"], {},
    )
else:
    settings = {**config["surface"], **config["presets"][preset]}
    table = run_build_mesh(
        "segmentation", folder / "level.nii.gz", folder / f"{preset}.h5",
        folder / f"{preset}.vtu", folder / f"{preset}.csv", settings, {}, {},
    )
    out = {k: table[k] for k in (
        "elements", "nodes", "min_dihedral_deg", "radius_ratio_p5", "lv_cavity_volume_ml",
        "rv_cavity_volume_ml", "solid_volume_ml",
    )}
out["seconds"] = time.perf_counter() - start
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps(out))
"""


def run(step: str, preset: str, folder: Path) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", CHILD, step, preset, str(folder), str(REPO)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["default", "paper"])
    args = parser.parse_args()

    import yaml

    from cardiocal.synth.phantom import PhantomGeometry

    truth = PhantomGeometry.from_truth(
        yaml.safe_load((REPO / "data/truth/truth.yaml").read_text())
    ).volumes_ml()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        seg = run("segment", "-", folder)
        print(
            f"segmentation (N4 + filter + threshold + morphology): {seg['seconds']:.1f} s, peak "
            f"{seg['peak_mb']:.0f} MB"
        )
        print(
            "preset   elements   nodes  mesh_s  peak_MB  min_dihedral  rho_p5  LV_err%  RV_err%  "
            "solid_err%"
        )
        for preset in args.presets:
            r = run("mesh", preset, folder)
            err = {
                k: 100 * (r[f"{k}_volume_ml"] / truth[k] - 1)
                for k in ("lv_cavity", "rv_cavity", "solid")
            }
            print(
                f"{preset:8s} {r['elements']:8d} {r['nodes']:7d} {r['seconds']:7.1f} "
                f"{r['peak_mb']:8.0f} {r['min_dihedral_deg']:12.1f} {r['radius_ratio_p5']:7.2f} "
                f"{err['lv_cavity']:+8.2f} {err['rv_cavity']:+8.2f} {err['solid']:+10.2f}"
            )
    print("paper mesh-B: 85515 ten-node tetrahedra, 124382 nodes")


if __name__ == "__main__":
    main()
