# What the calibrated 1D fibre gets wrong, why, and the gain of the extension (Caruel 2013 section 4).


rule discrepancy_fiber:
    input:
        twitches=raw(config["papillary"]["twitches"]),
        specimen=raw(config["papillary"]["specimen"]),
        calibration=RESULTS / "fiber" / "calibration.json",
    output:
        json=RESULTS / "discrepancy" / "fiber.json",
        figure=report(
            RESULTS / "discrepancy" / "fiber_residuals.png",
            caption="../report/discrepancy_fiber.rst",
            category="6. Discrepancy",
        ),
    log:
        RESULTS / "logs" / "discrepancy_fiber.log",
    benchmark:
        RESULTS / "benchmarks" / "discrepancy_fiber.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=36,
    params:
        discrepancy_fiber=config["discrepancy_fiber"],
        configfiles=CONFIG_SOURCE,
        library=library("discrepancy_fiber"),
    script:
        "../scripts/discrepancy_fiber.py"


FINAL_TARGETS += [
    RESULTS / "discrepancy" / "fiber.json",
    RESULTS / "discrepancy" / "fiber_residuals.png",
]
