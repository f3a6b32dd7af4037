# Apex-plane motion from the camera marker tracks (Zhu 2014, section 3, eq. 1, Figs 3-4).


rule fit_apex_motion:
    input:
        tracks=case_file("markers"),
        cameras=raw(config["motion"]["cameras"]),
    output:
        motion=RESULTS / "motion" / "case_{case}.h5",
    log:
        RESULTS / "logs" / "fit_apex_motion" / "case_{case}.log",
    benchmark:
        RESULTS / "benchmarks" / "fit_apex_motion" / "case_{case}.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        apex_marker=config["motion"]["apex_marker"],
        w_cameras=config["motion"]["w_cameras"],
        cycle_period_s=config["motion"]["cycle_period_s"],
        grid_step_s=config["motion"]["grid_step_s"],
        spline=config["motion"]["spline"],
        library=library("fit_apex_motion"),
    script:
        "../scripts/fit_apex_motion.py"


rule plot_apex_motion:
    input:
        motion=RESULTS / "motion" / "case_{case}.h5",
    output:
        figure=report(
            RESULTS / "motion" / "case_{case}.png",
            caption="../report/apex_motion.rst",
            category="1. Apex motion",
            labels={"case": "{case}"},
        ),
    log:
        RESULTS / "logs" / "plot_apex_motion" / "case_{case}.log",
    benchmark:
        RESULTS / "benchmarks" / "plot_apex_motion" / "case_{case}.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        library=library("plot_apex_motion"),
    script:
        "../scripts/plot_apex_motion.py"


# Markers 1-4 screened once (robust spline, rest positions) for every rule that compares with them.
rule screen_markers:
    input:
        tracks=case_file("markers"),
        cameras=raw(config["motion"]["cameras"]),
    output:
        markers=RESULTS / "markers" / "case_{case}.h5",
    log:
        RESULTS / "logs" / "screen_markers" / "case_{case}.log",
    benchmark:
        RESULTS / "benchmarks" / "screen_markers" / "case_{case}.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        markers=config["phantom_fe"]["markers"],
        spline=config["motion"]["spline"],
        library=library("screen_markers"),
    script:
        "../scripts/screen_markers.py"


FINAL_TARGETS += expand(
    RESULTS / "motion" / "case_{case}.{ext}", case=CASES, ext=["h5", "png"]
)
