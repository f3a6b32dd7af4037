# Phantom simulation and its comparison with the measured markers (Zhu 2014, sections 4.2.3-5.3).


rule simulate_phantom:
    input:
        mesh=RESULTS / "mesh" / "phantom.h5",
        motion=RESULTS / "motion" / "case_{case}.h5",
        markers=RESULTS / "markers" / "case_{case}.h5",
    output:
        h5=RESULTS / "fe" / "case_{case}.h5",
        xdmf=RESULTS / "fe" / "case_{case}_fields.xdmf",
        xdmf_h5=RESULTS / "fe" / "case_{case}_fields.h5",
    log:
        RESULTS / "logs" / "simulate_phantom" / "case_{case}.log",
    benchmark:
        RESULTS / "benchmarks" / "simulate_phantom" / "case_{case}.tsv"
    # One thread: with two, MKL/PARDISO's parallel reductions change the last bits run to run
    # (fields up to 4e-8 relative); on one thread two builds are bitwise identical.
    threads: 1
    resources:
        mem_mb=RULE_RESOURCES["simulate_phantom"]["mem_mb"],
        runtime=RULE_RESOURCES["simulate_phantom"]["runtime_min"],
    params:
        fe=FE,
        apex_marker=config["motion"]["apex_marker"],
        library=library("simulate_phantom"),
    script:
        "../scripts/simulate_phantom.py"


rule compare_markers:
    input:
        fe=RESULTS / "fe" / "case_{case}.h5",
        markers=RESULTS / "markers" / "case_{case}.h5",
    output:
        json=RESULTS / "compare" / "markers_case_{case}.json",
        figure=report(
            RESULTS / "compare" / "markers_case_{case}.png",
            caption="../report/compare_markers.rst",
            category="2. Phantom simulation",
            labels={"figure": "Fig 5: markers", "case": "{case}"},
        ),
    log:
        RESULTS / "logs" / "compare_markers" / "case_{case}.log",
    benchmark:
        RESULTS / "benchmarks" / "compare_markers" / "case_{case}.tsv"
    threads: 1
    resources:
        mem_mb=RULE_RESOURCES["compare_markers"]["mem_mb"],
        runtime=RULE_RESOURCES["compare_markers"]["runtime_min"],
    params:
        library=library("compare_markers"),
    script:
        "../scripts/compare_markers.py"


rule plot_phantom:
    input:
        fe=expand(RESULTS / "fe" / "case_{case}.h5", case=CASES),
        mesh=RESULTS / "mesh" / "phantom.h5",
    output:
        volumes=report(
            RESULTS / "fe" / "cavity_volumes.png",
            caption="../report/phantom_volumes.rst",
            category="2. Phantom simulation",
            labels={"figure": "Fig 11: cavity volumes", "case": "all"},
        ),
        transmural=report(
            RESULTS / "fe" / "transmural_strains.png",
            caption="../report/phantom_transmural.rst",
            category="2. Phantom simulation",
            labels={"figure": "Figs 13-14: transmural strains", "case": "all"},
        ),
        shape=report(
            RESULTS / "fe" / "deformed_shape.png",
            caption="../report/phantom_shape.rst",
            category="2. Phantom simulation",
            labels={"figure": "Figs 6-7: shape", "case": "all"},
        ),
        stress=report(
            RESULTS / "fe" / "stress_section.png",
            caption="../report/phantom_stress.rst",
            category="2. Phantom simulation",
            labels={"figure": "Fig 10: Cauchy stress", "case": "all"},
        ),
    log:
        RESULTS / "logs" / "plot_phantom.log",
    benchmark:
        RESULTS / "benchmarks" / "plot_phantom.tsv"
    threads: 1
    resources:
        mem_mb=RULE_RESOURCES["plot_phantom"]["mem_mb"],
        runtime=RULE_RESOURCES["plot_phantom"]["runtime_min"],
    params:
        cases=CASES,
        library=library("plot_phantom"),
    script:
        "../scripts/plot_phantom.py"


FINAL_TARGETS += expand(
    RESULTS / "compare" / "markers_case_{case}.{ext}", case=CASES, ext=["json", "png"]
)
FINAL_TARGETS += [
    str(RESULTS / "fe" / name)
    for name in (
        "cavity_volumes.png",
        "transmural_strains.png",
        "deformed_shape.png",
        "stress_section.png",
    )
]
