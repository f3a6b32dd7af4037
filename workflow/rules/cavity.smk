# 0D ventricle with the muscle law, valves and a two-stage Windkessel (Caruel 2013 section 2.1, Fig 4).


rule simulate_cavity0d:
    input:
        unpack(cavity_law_input),
    output:
        h5=RESULTS / "cavity0d" / "{set}.h5",
        json=RESULTS / "cavity0d" / "{set}.json",
    log:
        RESULTS / "logs" / "simulate_cavity0d" / "{set}.log",
    benchmark:
        RESULTS / "benchmarks" / "simulate_cavity0d" / "{set}.tsv"
    wildcard_constraints:
        set="paper|calibrated",
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        cavity0d=config["cavity0d"],
        paper_law=config["fiber"]["law"],
        configfiles=CONFIG_SOURCE,
        library=library("simulate_cavity0d"),
    script:
        "../scripts/simulate_cavity0d.py"


rule plot_cavity0d:
    input:
        h5=RESULTS / "cavity0d" / "{set}.h5",
        json=RESULTS / "cavity0d" / "{set}.json",
    output:
        figure=report(
            RESULTS / "cavity0d" / "{set}.png",
            caption="../report/cavity0d.rst",
            category="5. Cavity 0D",
            labels={"set": "{set}"},
        ),
    log:
        RESULTS / "logs" / "plot_cavity0d" / "{set}.log",
    benchmark:
        RESULTS / "benchmarks" / "plot_cavity0d" / "{set}.tsv"
    wildcard_constraints:
        set="paper|calibrated",
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        library=library("plot_cavity0d"),
    script:
        "../scripts/plot_cavity0d.py"


rule calibrate_cavity0d:
    input:
        loop=raw(config["pv"]["loop"]),
        subject=raw(config["pv"]["subject"]),
        calibration=RESULTS / "fiber" / "calibration.json",
    output:
        h5=RESULTS / "cavity0d" / "pv_calibration.h5",
        json=RESULTS / "cavity0d" / "pv_calibration.json",
        figure=report(
            RESULTS / "cavity0d" / "pv_calibration.png",
            caption="../report/pv_calibration.rst",
            category="5. Cavity 0D",
        ),
    log:
        RESULTS / "logs" / "calibrate_cavity0d.log",
    benchmark:
        RESULTS / "benchmarks" / "calibrate_cavity0d.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        cavity0d=config["cavity0d"],
        configfiles=CONFIG_SOURCE,
        library=library("calibrate_cavity0d"),
    script:
        "../scripts/calibrate_cavity0d.py"


FINAL_TARGETS += [
    str(RESULTS / "cavity0d" / f"pv_calibration.{ext}") for ext in ("h5", "json", "png")
]
FINAL_TARGETS += expand(
    RESULTS / "cavity0d" / "{set}.{ext}",
    set=config["cavity0d"]["sets"],
    ext=["h5", "json", "png"],
)
