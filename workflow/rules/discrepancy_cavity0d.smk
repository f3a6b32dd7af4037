# What the calibrated 0D ventricle gets wrong about the PV recording, why, and the gain of the extension.


rule discrepancy_cavity0d:
    input:
        loop=raw(config["pv"]["loop"]),
        subject=raw(config["pv"]["subject"]),
        calibration=RESULTS / "fiber" / "calibration.json",
        pv_h5=RESULTS / "cavity0d" / "pv_calibration.h5",
        pv_json=RESULTS / "cavity0d" / "pv_calibration.json",
    output:
        json=RESULTS / "discrepancy" / "cavity0d.json",
        figure=report(
            RESULTS / "discrepancy" / "cavity0d_residuals.png",
            caption="../report/discrepancy_cavity0d.rst",
            category="6. Discrepancy",
        ),
    log:
        RESULTS / "logs" / "discrepancy_cavity0d.log",
    benchmark:
        RESULTS / "benchmarks" / "discrepancy_cavity0d.tsv"
    threads: 1
    resources:
        mem_mb=800,
        runtime=15,
    params:
        discrepancy_cavity0d=config["discrepancy_cavity0d"],
        cavity0d=config["cavity0d"],
        configfiles=CONFIG_SOURCE,
        library=library("discrepancy_cavity0d"),
    script:
        "../scripts/discrepancy_cavity0d.py"


FINAL_TARGETS += [
    RESULTS / "discrepancy" / "cavity0d.json",
    RESULTS / "discrepancy" / "cavity0d_residuals.png",
]
