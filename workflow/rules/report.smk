# The report's front page: the discrepancy findings in plain sentences, read from the results.
# workflow/report/workflow.rst (the report's global description) includes the file this writes.


rule summarize_findings:
    input:
        phantom=RESULTS / "discrepancy" / "phantom.json",
        fiber=RESULTS / "discrepancy" / "fiber.json",
        cavity0d=RESULTS / "discrepancy" / "cavity0d.json",
        markers=expand(RESULTS / "compare" / "markers_case_{case}.json", case=CASES),
    output:
        findings=RESULTS / "report" / "findings.rst",
    log:
        RESULTS / "logs" / "summarize_findings.log",
    benchmark:
        RESULTS / "benchmarks" / "summarize_findings.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        cases=CASES,
        library=library("summarize_findings"),
    script:
        "../scripts/summarize_findings.py"


CAPTION_SNIPPETS = (
    [
        "volumes",
        "fe_fields",
        "fiber",
        "mesh",
        "discrepancy_phantom",
        "discrepancy_fiber",
        "discrepancy_cavity0d",
    ]
    + [f"markers_case_{case}" for case in CASES]
    + [f"motion_case_{case}" for case in CASES]
    + [f"strain_case_{case}" for case in TAGGED_CASES]
    + [f"cavity0d_{name}" for name in config["cavity0d"]["sets"]]
    + ["pv_calibration"]
)


rule caption_numbers:
    input:
        markers=expand(RESULTS / "compare" / "markers_case_{case}.json", case=CASES),
        motion=expand(RESULTS / "motion" / "case_{case}.h5", case=CASES),
        fe=expand(RESULTS / "fe" / "case_{case}.h5", case=CASES),
        strain=expand(
            RESULTS / "compare" / "strain_case_{case}.json", case=TAGGED_CASES
        ),
        cavity=expand(
            RESULTS / "cavity0d" / "{set}.json", set=config["cavity0d"]["sets"]
        ),
        calibration=RESULTS / "fiber" / "calibration.json",
        pv_calibration=RESULTS / "cavity0d" / "pv_calibration.json",
        discrepancy_phantom=RESULTS / "discrepancy" / "phantom.json",
        discrepancy_fiber=RESULTS / "discrepancy" / "fiber.json",
        discrepancy_cavity0d=RESULTS / "discrepancy" / "cavity0d.json",
        quality=RESULTS / "mesh" / "quality.csv",
        segmentation=lambda wildcards: (
            []
            if config["mesh"]["source"] == "file"
            else [RESULTS / "mesh" / "segmentation.json"]
        ),
    output:
        [RESULTS / "report" / "numbers" / f"{name}.rst" for name in CAPTION_SNIPPETS],
    log:
        RESULTS / "logs" / "caption_numbers.log",
    benchmark:
        RESULTS / "benchmarks" / "caption_numbers.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        cases=CASES,
        tagged_cases=TAGGED_CASES,
        sets=config["cavity0d"]["sets"],
        snippets=CAPTION_SNIPPETS,
        library=library("caption_numbers"),
    script:
        "../scripts/caption_numbers.py"


FINAL_TARGETS += [str(RESULTS / "report" / "findings.rst")]
FINAL_TARGETS += [
    str(RESULTS / "report" / "numbers" / f"{name}.rst") for name in CAPTION_SNIPPETS
]
