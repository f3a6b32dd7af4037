"""cardiocal: measured heart-mechanics data -> simulation -> what the model gets wrong, why, and the
gain of fixing it."""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("cardiocal")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from cardiocal.errors import CardiocalError, InputError  # noqa: E402

__all__ = ["__version__", "CardiocalError", "InputError", "source_hash"]


def source_hash() -> str:
    """SHA-256 (first 16 hex digits) of every module of the installed package.

    Stored in every result's ``/meta`` (the code that wrote it). The workflow's rules hash only the
    modules their script imports: :func:`cardiocal.provenance.script_source_hash`.
    """
    from cardiocal.provenance import all_modules, source_hash_of

    return source_hash_of(all_modules())
