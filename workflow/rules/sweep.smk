# Summary figure of the phantom's Paramspace sweep (config discrepancy_phantom.sweep, rule
# sweep_phantom), on request only: snakemake results/discrepancy/sweep_phantom.png


rule plot_sweep_phantom:
    input:
        sweep=expand(
            RESULTS / "discrepancy" / "sweep" / "case_{case}" / "{point}.h5",
            case=CASES,
            point=PHANTOM_SWEEP.instance_patterns,
        ),
        analysis=RESULTS / "discrepancy" / "phantom.json",
    output:
        figure=report(
            RESULTS / "discrepancy" / "sweep_phantom.png",
            caption="../report/sweep_phantom.rst",
            category="6. Discrepancy",
            labels={"model": "phantom FE", "figure": "sweep of the FE candidates"},
        ),
    log:
        RESULTS / "logs" / "plot_sweep_phantom.log",
    benchmark:
        RESULTS / "benchmarks" / "plot_sweep_phantom.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        cases=CASES,
        points=list(PHANTOM_SWEEP.instance_patterns),
        library=library("plot_sweep_phantom"),
    script:
        "../scripts/plot_sweep_phantom.py"
