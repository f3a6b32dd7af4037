# Strains from tagged MRI by B-spline deformable image registration, compared with the FE
# (Zhu 2014, section 5.2, Figs 8-9). Cases with a `tagged` entry in config only.

STRAIN = config["strain"]


rule bsdir_strain:
    input:
        tagged=case_file("tagged"),
        sectors=raw(STRAIN["sectors"]),
        fe=RESULTS / "fe" / "case_{case}.h5",
        mesh=RESULTS / "mesh" / "phantom.h5",
    output:
        h5=RESULTS / "strain" / "case_{case}.h5",
        json=RESULTS / "compare" / "strain_case_{case}.json",
        figure=report(
            RESULTS / "strain" / "case_{case}.png",
            caption="../report/strain.rst",
            category="3. Tagged-MRI strain",
            labels={"figure": "Fig 9: BSDIR vs FE", "case": "{case}"},
        ),
    log:
        RESULTS / "logs" / "bsdir_strain" / "case_{case}.log",
    benchmark:
        RESULTS / "benchmarks" / "bsdir_strain" / "case_{case}.tsv"
    threads: STRAIN["bsdir"]["threads"]
    resources:
        mem_mb=1200,
        runtime=40 if STRAIN["registration_error"]["estimate"] else 9,
    params:
        bsdir=STRAIN["bsdir"],
        registration_error=STRAIN["registration_error"],
        shear_modulus_kpa=config["phantom_fe"]["shear_modulus_kpa"],
        library=library("bsdir_strain"),
    script:
        "../scripts/bsdir_strain.py"


FINAL_TARGETS += expand(
    RESULTS / "compare" / "strain_case_{case}.json", case=TAGGED_CASES
)
FINAL_TARGETS += expand(RESULTS / "strain" / "case_{case}.png", case=TAGGED_CASES)
