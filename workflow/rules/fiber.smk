# 1D fibre model calibrated on papillary-muscle twitches (Caruel 2013, sections 1, 2.2, 3; Figs 2-3).


rule calibrate_fiber:
    input:
        twitches=raw(config["papillary"]["twitches"]),
        specimen=raw(config["papillary"]["specimen"]),
    output:
        h5=RESULTS / "fiber" / "calibration.h5",
        json=RESULTS / "fiber" / "calibration.json",
    log:
        RESULTS / "logs" / "calibrate_fiber.log",
    benchmark:
        RESULTS / "benchmarks" / "calibrate_fiber.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        fiber=config["fiber"],
        configfiles=CONFIG_SOURCE,
        library=library("calibrate_fiber"),
    script:
        "../scripts/calibrate_fiber.py"


rule plot_fiber:
    input:
        h5=RESULTS / "fiber" / "calibration.h5",
        json=RESULTS / "fiber" / "calibration.json",
    output:
        traces=report(
            RESULTS / "fiber" / "twitches.png",
            caption="../report/fiber_twitches.rst",
            category="4. Papillary fibre",
        ),
        hill=report(
            RESULTS / "fiber" / "hill.png",
            caption="../report/fiber_hill.rst",
            category="4. Papillary fibre",
        ),
    log:
        RESULTS / "logs" / "plot_fiber.log",
    benchmark:
        RESULTS / "benchmarks" / "plot_fiber.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        library=library("plot_fiber"),
    script:
        "../scripts/plot_fiber.py"


FINAL_TARGETS += [
    RESULTS / "fiber" / "calibration.h5",
    RESULTS / "fiber" / "calibration.json",
    RESULTS / "fiber" / "twitches.png",
    RESULTS / "fiber" / "hill.png",
]
