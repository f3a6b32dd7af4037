"""A rule's library param hashes exactly the package code its script runs (cardiocal.provenance)."""

from __future__ import annotations

import re

import cardiocal
from cardiocal import provenance

TOY = {
    "__init__.py": "from toypkg.errors import Oops\n",
    "errors.py": "class Oops(Exception):\n    pass\n",
    "a/__init__.py": "",
    "a/core.py": (
        "import numpy\n\n\ndef f():\n    from toypkg.b.util import g  # imported lazily, still "
        "followed\n    return g()\n"
    ),
    "b/__init__.py": "from toypkg import c\n",
    "b/util.py": "def g():\n    return 1\n",
    "c.py": "X = 1\n",
    "unrelated.py": "import toypkg.a.core\n",
}


def toy_package(tmp_path):
    root = tmp_path / "toypkg"
    for name, text in TOY.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    script = tmp_path / "script.py"
    script.write_text("from toypkg.a.core import f\n\nf()\n")
    return root, script


def test_closure_follows_imports_through_the_package(tmp_path):
    root, script = toy_package(tmp_path)
    assert provenance.module_closure([script], root) == {
        "toypkg",
        "toypkg.errors",
        "toypkg.a",
        "toypkg.a.core",
        "toypkg.b",
        "toypkg.b.util",
        "toypkg.c",
    }


def test_hash_changes_with_imported_code_only(tmp_path):
    root, script = toy_package(tmp_path)
    before = provenance.script_source_hash(script, root)
    (root / "unrelated.py").write_text("import toypkg.a.core\nY = 2\n")
    assert provenance.script_source_hash(script, root) == before
    (root / "b" / "util.py").write_text("def g():\n    return 2\n")
    changed = provenance.script_source_hash(script, root)
    assert changed != before
    (root / "c.py").write_text("X = 2\n")  # reached through `from toypkg import c` in b/__init__
    assert provenance.script_source_hash(script, root) != changed


def test_scripts_hash_their_own_stage_and_not_the_others(repo_root):
    scripts = repo_root / "workflow" / "scripts"
    motion = provenance.module_closure([scripts / "fit_apex_motion.py"])
    assert {
        "cardiocal.motion.apex",
        "cardiocal.motion.spline",
        "cardiocal.io.atomic",
        "cardiocal.errors",
    } <= motion
    assert not any(
        m.startswith(("cardiocal.fe", "cardiocal.muscle", "cardiocal.discrepancy")) for m in motion
    )
    fiber = provenance.module_closure([scripts / "calibrate_fiber.py"])
    assert "cardiocal.reduced.fiber1d" in fiber and not any(
        m.startswith(("cardiocal.fe", "cardiocal.motion")) for m in fiber
    )
    assert "cardiocal.fe.solver" in provenance.module_closure([scripts / "simulate_phantom.py"])


def test_no_script_reaches_an_import_by_computed_name(repo_root):
    for script in sorted((repo_root / "workflow" / "scripts").glob("*.py")):
        assert provenance.dynamic_imports(provenance.module_closure([script])) == [], script.name
    assert provenance.dynamic_imports(["cardiocal.synth"]) == [
        "cardiocal.synth"
    ]  # the check can fail


def test_whole_package_hash_covers_every_module():
    modules = provenance.all_modules()
    assert (
        "cardiocal" in modules
        and "cardiocal.fe.solver" in modules
        and "cardiocal.provenance" in modules
    )
    assert cardiocal.source_hash() == provenance.source_hash_of(modules)


def test_every_rule_hashes_the_script_it_runs(repo_root):
    """Each rule with a script passes library=library("<that script>") (checked in the rules'
    text)."""
    run = set()
    for path in sorted((repo_root / "workflow" / "rules").glob("*.smk")):
        for block in re.split(r"\n(?=rule \w+:)", path.read_text()):
            script = re.search(r'script:\s*"\.\./scripts/(\w+)\.py"', block)
            if script is None:
                continue
            run.add(script.group(1))
            assert re.search(rf'library=library\("{script.group(1)}"\)', block), (
                f"{path.name}: {block.splitlines()[0]}"
            )
    # every script has a rule (build_mesh.py runs in two: the stage's mesh and its refinement)
    assert run == {path.stem for path in (repo_root / "workflow" / "scripts").glob("*.py")}
