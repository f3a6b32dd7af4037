"""Benchmark: tangent-linear sensitivities of the phantom FE against whole solves, and their cost.

The phantom's model parameters at the baseline (Zhu 2014: base fixed, apex rigidly driven,
neo-Hookean) on a mesh of the exact truth shape (:func:`cardiocal.synth.truth_run.truth_mesh`,
``--element-size`` mm, default the model's 5.5) driven by the truth's apex motion of case A over
the first ``--steps`` load steps of the configured time step:

* ``mu_kpa``: under displacement conditions only the kinematics of an incompressible neo-Hookean
  body do not depend on mu, so du/dmu must vanish (reported as max |du/dmu| mu / max |u|);
* ``stiffening`` (Yeoh C2 / C1 at 0, :func:`cardiocal.fe.sensitivities`) against central
  differences of two solves at +-h, h = 0.002, 0.001, 0.0005;
* ``base_flexibility`` and ``apex_bond_flexibility`` (f = 1/k at 0, mm/kPa;
  :func:`cardiocal.fe.flexibility_sensitivity`) against the Richardson extrapolation
  2 D(f) - D(2 f) of one-sided differences of solves on a spring base or a compliant bond,
  f mu = 4e-5, 2e-5, 1e-5 mm.

Relative error is max |tangent - difference| / max |difference| over every node and step; both
differences err by O(h^2), so the error must fall fourfold a halving (the observed order, 2)
until the solves' own error (their tolerance over h) takes over. The steps are small because the
response is far from linear at the rims, where a fixed or bonded face meets the free surface and
the reaction is singular.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--element-size", type=float, default=5.5, help="mesh size, mm")
    parser.add_argument("--steps", type=int, default=6, help="load steps of the cycle solved")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument(
        "--output", type=Path, default=ROOT / "results" / "benchmarks" / "fe_sensitivity.json"
    )
    parser.add_argument("--docs", action="store_true", help="write the table into docs/phantom.md")
    args = parser.parse_args()
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[variable] = str(args.threads)

    from threadpoolctl import threadpool_info

    from cardiocal.fe import (
        Fixed,
        NeoHookean,
        Options,
        Problem,
        Spring,
        Yeoh,
        flexibility_sensitivity,
        sensitivities,
    )
    from cardiocal.io import Meta, write_json
    from cardiocal.phantom.drive import apex_drive
    from cardiocal.phantom.simulate import cycle_times
    from cardiocal.synth.truth_run import truth_mesh, truth_motion_table

    truth = yaml.safe_load((ROOT / "data" / "truth" / "truth.yaml").read_text())
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    mu = float(config["phantom_fe"]["shear_modulus_kpa"])
    step_s = float(config["phantom_fe"]["time_step_s"])
    mesh, _ = truth_mesh(truth, args.element_size)
    motion = truth_motion_table(truth, "A")
    times = (cycle_times(float(motion.time_s[-1] - motion.time_s[0]), step_s) + motion.time_s[0])[
        : args.steps
    ]
    options = Options(relative_tolerance=1e-11, absolute_tolerance=1e-12, progress=False)
    rigid = apex_drive(motion)
    # with a bond of k ~ 5e5 kPa/mm the Newton residual stalls at 5e-11 mN (rounding of the bond's
    # large nodal forces), above the 1e-12 asked of the baseline
    stiff = Options(relative_tolerance=1e-10, absolute_tolerance=1e-10, progress=False)

    def solve(material, bcs, space=None, options=options):
        start = time.perf_counter()
        problem = Problem(mesh, material, bcs, options, space=space)
        solution = problem.solve(times, start=float(motion.time_s[0]))
        return problem, solution, time.perf_counter() - start

    problem, baseline, solve_s = solve(NeoHookean(mu), [Fixed("base"), rigid])
    space = problem.space
    u = baseline.displacement_mm
    report = {
        "mesh": {
            "element_size_mm": args.element_size,
            "elements": int(mesh.t.shape[1]),
            "unknowns": int(space.n),
        },
        "steps": int(times.size),
        "step_s": step_s,
        "solve_s": solve_s,
        "parameters": {},
    }

    def record(name, tangent, differences, seconds, how):
        """Errors of the tangent against differences at steps h, h/2, h/4 and the observed order."""
        errors = [float(np.abs(tangent - d).max() / np.abs(d).max()) for d in differences]
        order = [float(np.log2(a / b)) for a, b in zip(errors, errors[1:], strict=False)]
        report["parameters"][name] = {
            "relative_errors": errors,
            "observed_order": order,
            "sensitivity_s": seconds,
            "check": how,
            "max_abs": float(np.abs(tangent).max()),
        }
        print(
            (
                f"{name:22s} relative errors {', '.join(f'{e:.2e}' for e in errors)} (halving h; "
                f"order {', '.join(f'{o:.2f}' for o in order)}; {how}); sensitivities "
                f"{seconds:.1f} s"
            ),
            flush=True,
        )

    # mu and stiffening: tangent-linear, one call
    def material_of(theta):
        return Yeoh(0.5 * theta[0], 0.5 * theta[1] * theta[0], 0.0), [Fixed("base"), rigid]

    start = time.perf_counter()
    found = sensitivities(material_of, ("mu_kpa", "stiffening"), (mu, 0.0), problem, baseline)
    material_s = time.perf_counter() - start
    report["parameters"]["mu_kpa"] = {
        "relative_size": float(np.abs(found.displacement_mm[:, 0]).max() * mu / np.abs(u).max()),
        "sensitivity_s": material_s / 2,
        "check": "must vanish",
    }
    print(
        (
            f"{'mu_kpa':22s} max |du/dmu| mu / max |u| = "
            f"{report['parameters']['mu_kpa']['relative_size']:.1e} (must vanish)"
        ),
        flush=True,
    )
    steps = (0.002, 0.001, 0.0005)
    central = [
        (
            solve(*material_of((mu, h)), space)[1].displacement_mm
            - solve(*material_of((mu, -h)), space)[1].displacement_mm
        )
        / (2 * h)
        for h in steps
    ]
    record(
        "stiffening",
        found.displacement_mm[:, 1],
        central,
        material_s / 2,
        f"central differences, h = {', '.join(f'{h:g}' for h in steps)}: O(h^2)",
    )

    # flexibilities of the fixed base and of the rigid apex bond, at f = 0
    for name, boundary, variant in (
        ("base_flexibility", "base", lambda f: [Spring("base", 1.0 / f), rigid]),
        (
            "apex_bond_flexibility",
            "apex",
            lambda f: [Fixed("base"), apex_drive(motion, stiffness_kpa_per_mm=1.0 / f)],
        ),
    ):
        start = time.perf_counter()
        tangent = flexibility_sensitivity(problem, baseline, boundary)
        seconds = time.perf_counter() - start
        flexibilities = [f / mu for f in (8e-5, 4e-5, 2e-5, 1e-5)]  # f mu in mm
        one_sided = {
            f: (solve(NeoHookean(mu), variant(f), space, stiff)[1].displacement_mm - u) / f
            for f in flexibilities
        }
        richardson = [2 * one_sided[f] - one_sided[2 * f] for f in flexibilities[1:]]
        record(
            name,
            tangent,
            richardson,
            seconds,
            (
                "Richardson 2 D(f) - D(2 f) of one-sided differences, f mu = 4e-5, 2e-5, 1e-5 mm: "
                "O(f^2)"
            ),
        )

    report["blas"] = [
        {k: info.get(k) for k in ("internal_api", "num_threads", "architecture")}
        for info in threadpool_info()
    ]
    per_parameter = np.mean([p["sensitivity_s"] for p in report["parameters"].values()])
    report["sensitivity_over_solve"] = float(per_parameter / solve_s)
    print(
        f"one solve of {times.size} steps: {solve_s:.1f} s; a parameter's sensitivities: "
        f"{per_parameter:.1f} s ({100 * per_parameter / solve_s:.0f} % of a solve)"
    )
    write_json(
        args.output,
        report,
        Meta(
            params={
                "element_size_mm": args.element_size,
                "steps": args.steps,
                "threads": args.threads,
            }
        ),
    )
    table = markdown(report)
    print(table)
    if args.docs:
        from doc_blocks import write_block

        write_block(ROOT / "docs" / "phantom.md", "fe:sensitivity", table)


def markdown(report: dict) -> str:
    """The docs table of a report: each parameter's check, errors at the halved steps and their
    observed order, and the cost of its sensitivities against one solve."""
    mesh = report["mesh"]
    lines = [
        (
            "| parameter | check | relative error at h, h/2, h/4 | observed order | sensitivities "
            "(s) |"
        ),
        "|---|---|---|---|---|",
    ]
    for name, p in report["parameters"].items():
        if "relative_errors" in p:
            errors = ", ".join(f"{e:.1e}" for e in p["relative_errors"])
            order = ", ".join(f"{o:.2f}" for o in p["observed_order"])
            lines.append(
                f"| `{name}` | {p['check']} | {errors} | {order} | {p['sensitivity_s']:.1f} |"
            )
        else:
            lines.append(
                f"| `{name}` | {p['check']}: max abs(du/dmu) mu / max abs(u) = "
                f"{p['relative_size']:.1e} | - | - | {p['sensitivity_s']:.1f} |"
            )
    lines.append("")
    lines.append(
        f"Truth-shape mesh of {mesh['element_size_mm']:g} mm ({mesh['elements']} elements, "
        f"{mesh['unknowns']} unknowns), case A's first {report['steps']} steps of "
        f"{report['step_s']:g} s; one solve {report['solve_s']:.0f} s, a parameter's sensitivities "
        f"{100 * report['sensitivity_over_solve']:.0f} % of it (one thread)."
    )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
