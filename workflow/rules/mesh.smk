# MRI stack -> segmentation -> tagged 10-node tetrahedral mesh (Zhu 2014, section 2), or a user's mesh.

MESH = config["mesh"]


rule segment_mri:
    input:
        stack=raw(config["mri"]["stack"]),
    output:
        mask=RESULTS / "mesh" / "segmentation.nii.gz",
        level=RESULTS / "mesh" / "level.nii.gz",
        summary=RESULTS / "mesh" / "segmentation.json",
    log:
        RESULTS / "logs" / "segment_mri.log",
    benchmark:
        RESULTS / "benchmarks" / "segment_mri.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        segmentation=MESH["segmentation"],
        library=library("segment_mri"),
    script:
        "../scripts/segment_mri.py"


rule build_mesh:
    input:
        unpack(mesh_inputs),
    output:
        mesh=RESULTS / "mesh" / "phantom.h5",
        vtu=RESULTS / "mesh" / "phantom.vtu",
        quality=RESULTS / "mesh" / "quality.csv",
    log:
        RESULTS / "logs" / "build_mesh.log",
    benchmark:
        RESULTS / "benchmarks" / "build_mesh.tsv"
    threads: 1
    resources:
        mem_mb=RULE_RESOURCES["build_mesh"]["mem_mb"],
        runtime=RULE_RESOURCES["build_mesh"]["runtime_min"],
    params:
        source=MESH["source"],
        preset=MESH["preset"],
        settings={**MESH["surface"], **MESH["presets"][MESH["preset"]]},
        tags=MESH["import"]["tags"],
        library=library("build_mesh"),
    script:
        "../scripts/build_mesh.py"


rule build_refined_mesh:
    input:
        level=RESULTS / "mesh" / "level.nii.gz",
    output:
        mesh=RESULTS / "mesh" / "refined" / "phantom.h5",
        vtu=RESULTS / "mesh" / "refined" / "phantom.vtu",
        quality=RESULTS / "mesh" / "refined" / "quality.csv",
    log:
        RESULTS / "logs" / "build_refined_mesh.log",
    benchmark:
        RESULTS / "benchmarks" / "build_refined_mesh.tsv"
    threads: 1
    resources:
        mem_mb=RULE_RESOURCES["build_mesh"]["mem_mb"],
        runtime=RULE_RESOURCES["build_mesh"]["runtime_min"],
    params:
        source="segmentation",
        preset=MESH["preset"],
        settings=refined_mesh_settings(),
        tags=MESH["import"]["tags"],
        library=library("build_mesh"),
    script:
        "../scripts/build_mesh.py"


rule plot_mesh:
    input:
        stack=raw(config["mri"]["stack"]),
        mesh=RESULTS / "mesh" / "phantom.h5",
        mask=segmentation_mask,
    output:
        slices=report(
            RESULTS / "mesh" / "segmentation_slices.png",
            caption="../report/mesh_segmentation.rst",
            category="0. MRI and mesh",
        ),
        tags=report(
            RESULTS / "mesh" / "mesh_tags.png",
            caption="../report/mesh_tags.rst",
            category="0. MRI and mesh",
        ),
    log:
        RESULTS / "logs" / "plot_mesh.log",
    benchmark:
        RESULTS / "benchmarks" / "plot_mesh.tsv"
    threads: 1
    resources:
        mem_mb=600,
        runtime=5,
    params:
        library=library("plot_mesh"),
    script:
        "../scripts/plot_mesh.py"


FINAL_TARGETS += [
    RESULTS / "mesh" / name
    for name in (
        "phantom.h5",
        "phantom.vtu",
        "quality.csv",
        "segmentation_slices.png",
        "mesh_tags.png",
    )
]
