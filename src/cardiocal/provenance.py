"""Which library code a workflow script runs, and a hash of exactly that code.

Snakemake reruns a job when its params change, but it does not see the modules a script imports.
Each rule therefore passes ``library=library("<script>")`` (workflow/rules/common.smk), a param
holding the package version and :func:`script_source_hash` of its script: the SHA-256 of the
source of every ``cardiocal`` module the script imports, followed transitively through the
package (``import cardiocal.x``, ``from cardiocal.x import y`` and ``from cardiocal import x``
anywhere in a file, also inside functions). Importing ``cardiocal.a.b`` executes
``cardiocal/__init__.py`` and ``cardiocal/a/__init__.py`` too, so parent packages are included.

A change in ``cardiocal.fe`` then reruns the FE rules and nothing that does not import it.
Imports by computed name (``importlib.import_module``) cannot be followed statically:
:func:`dynamic_imports` lists the modules that use it, and the workflow tests assert that no
script's closure contains one.
"""

from __future__ import annotations

import ast
import hashlib
from collections.abc import Iterable
from pathlib import Path
from typing import cast

PACKAGE_ROOT = Path(__file__).resolve().parent


def module_file(module: str, root: Path = PACKAGE_ROOT) -> Path | None:
    """Source file of a package module (``cardiocal.io.atomic`` -> io/atomic.py), None if absent."""
    parts = module.split(".")
    if parts[0] != root.name:
        return None
    base = root.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _with_parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


def imports_of(source: str, root: Path = PACKAGE_ROOT) -> set[str]:
    """Package modules named by the import statements of one file's source (not transitively)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            # `from cardiocal.x import y`: y is a submodule or a name defined in cardiocal.x.
            names = [node.module] + [
                f"{node.module}.{alias.name}" for alias in node.names if alias.name != "*"
            ]
        else:
            continue
        for name in names:
            if name.split(".")[0] == root.name:
                found.update(m for m in _with_parents(name) if module_file(m, root) is not None)
    return found


def module_closure(sources: Iterable[str | Path], root: Path = PACKAGE_ROOT) -> set[str]:
    """Every package module the given files import, directly or through other package modules."""
    pending: set[str] = set()
    for path in sources:
        pending |= imports_of(Path(path).read_text(), root)
    seen: set[str] = set()
    while pending:
        module = pending.pop()
        if module in seen:
            continue
        seen.add(module)
        pending |= imports_of(cast(Path, module_file(module, root)).read_text(), root) - seen
    return seen


def source_hash_of(modules: Iterable[str], root: Path = PACKAGE_ROOT) -> str:
    """SHA-256 (first 16 hex digits) of the named modules' source files, in name order."""
    digest = hashlib.sha256()
    for module in sorted(set(modules)):
        path = module_file(module, root)
        if path is None:
            raise ValueError(f"{module}: not a module of the package at {root}")
        digest.update(str(path.relative_to(root.parent)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def script_source_hash(script: str | Path, root: Path = PACKAGE_ROOT) -> str:
    """:func:`source_hash_of` the package modules a script runs (its import closure)."""
    return source_hash_of(module_closure([script], root), root)


def all_modules(root: Path = PACKAGE_ROOT) -> list[str]:
    """Every module of the package (``__init__`` files as their package's name)."""
    names = []
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def dynamic_imports(modules: Iterable[str], root: Path = PACKAGE_ROOT) -> list[str]:
    """The modules among ``modules`` that import by computed name (their targets are not hashed)."""
    flagged = []
    for module in sorted(modules):
        tree = ast.parse(cast(Path, module_file(module, root)).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                func = node.func
                name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
                if name in ("import_module", "__import__"):
                    flagged.append(module)
                    break
    return flagged
