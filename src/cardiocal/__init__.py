"""cardiocal: measured heart-mechanics data -> simulation -> what the model gets wrong, why, and the gain of fixing it."""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("cardiocal")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from cardiocal.errors import CardiocalError, InputError  # noqa: E402

__all__ = ["__version__", "CardiocalError", "InputError", "source_hash"]


def source_hash() -> str:
    """SHA-256 (first 16 hex digits) of every ``.py`` file of the installed package.

    Passed to every Snakemake rule as a param, so that a change in the library reruns the rules it
    touches (Snakemake does not track modules a script imports).
    """
    import hashlib
    from pathlib import Path

    root = Path(__file__).parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]
