"""One BLAS thread for the small dense solves of the reduced models.

``threadpoolctl.threadpool_limits`` scans the process's loaded libraries on every call (about 2 ms,
longer than a whole 0D beat); :func:`one_blas_thread` scans once, at its first call, and reuses
that controller (a BLAS library loaded after the first call is not limited).
"""

from __future__ import annotations

from functools import cache

from threadpoolctl import ThreadpoolController


@cache
def _controller() -> ThreadpoolController:
    return ThreadpoolController()


def one_blas_thread():
    """A context manager limiting BLAS to one thread (threadpoolctl) inside it."""
    return _controller().limit(limits=1, user_api="blas")
