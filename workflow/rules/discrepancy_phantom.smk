# What the phantom simulation gets wrong, why, and the gain of the extension.
# the cases whose tagged-MRI strains the discrepancy fits beside the markers (none without components)
STRAIN_WITNESS_CASES = TAGGED_CASES if DP["strain_witness"]["components"] else []


rule sweep_phantom:
    input:
        mesh=RESULTS / "mesh" / "phantom.h5",
        motion=RESULTS / "motion" / "case_{case}.h5",
        markers=RESULTS / "markers" / "case_{case}.h5",
    output:
        sweep=RESULTS
        / "discrepancy"
        / "sweep"
        / "case_{case}"
        / f"{PHANTOM_SWEEP.wildcard_pattern}.h5",
    log:
        RESULTS
        / "logs"
        / "sweep_phantom"
        / "case_{case}"
        / f"{PHANTOM_SWEEP.wildcard_pattern}.log",
    benchmark:
        RESULTS
        / "benchmarks"
        / "sweep_phantom"
        / "case_{case}"
        / f"{PHANTOM_SWEEP.wildcard_pattern}.tsv"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    params:
        point=PHANTOM_SWEEP.instance,
        fe=FE,
        apex_marker=config["motion"]["apex_marker"],
        time_step_s=DP["time_step_s"],
        library=library("sweep_phantom"),
    script:
        "../scripts/sweep_phantom.py"


rule discrepancy_phantom:
    input:
        unpack(refined_mesh_input),
        mesh=RESULTS / "mesh" / "phantom.h5",
        motion=expand(RESULTS / "motion" / "case_{case}.h5", case=CASES),
        compare=expand(RESULTS / "compare" / "markers_case_{case}.json", case=CASES),
        markers=expand(RESULTS / "markers" / "case_{case}.h5", case=CASES),
        strain=expand(
            RESULTS / "strain" / "case_{case}.h5",
            case=STRAIN_WITNESS_CASES,
        ),
    output:
        json=RESULTS / "discrepancy" / "phantom.json",
        fe_runs=RESULTS / "discrepancy" / "phantom_fe_runs.h5",
        figure=report(
            RESULTS / "discrepancy" / "phantom_residuals.png",
            caption="../report/discrepancy_phantom.rst",
            category="6. Discrepancy",
            labels={"model": "phantom FE", "figure": "residuals before and after"},
        ),
    log:
        RESULTS / "logs" / "discrepancy_phantom.log",
    benchmark:
        RESULTS / "benchmarks" / "discrepancy_phantom.tsv"
    threads: 2
    resources:
        mem_mb=3300,
        runtime=15,
    params:
        cases=CASES,
        strain_cases=STRAIN_WITNESS_CASES,
        fe=FE,
        apex_marker=config["motion"]["apex_marker"],
        time_step_s=DP["time_step_s"],
        fe_runs=DP["fe_runs"],
        strain_witness=DP["strain_witness"],
        mesh_error=DP["mesh_error"],
        geometry_error=DP["geometry_error"],
        analysis={
            k: v
            for k, v in DP.items()
            if k
            not in (
                "sweep",
                "time_step_s",
                "fe_runs",
                "strain_witness",
                "mesh_error",
                "geometry_error",
            )
        },
        configfiles=CONFIG_SOURCE,
        library=library("discrepancy_phantom"),
    script:
        "../scripts/discrepancy_phantom.py"


FINAL_TARGETS += [
    str(RESULTS / "discrepancy" / "phantom.json"),
    str(RESULTS / "discrepancy" / "phantom_fe_runs.h5"),
    str(RESULTS / "discrepancy" / "phantom_residuals.png"),
]
