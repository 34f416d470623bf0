"""One BLAS thread for refimpl's commands, unless the user chose a thread count.

refimpl's products do not depend on the BLAS thread count (A-263), so the count is only a matter of speed.
The products are small (22 → 64 → 64 → 11 networks) and the commands already run a process per core; a
second BLAS thread per process only waits for work, and on a loaded machine OpenBLAS's waiting threads cost
up to 10× the CPU time (docs/performance.md). The limit needs threadpoolctl (in the ``test`` extra); without
it, or when ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS`` or ``MKL_NUM_THREADS`` is set, nothing changes.
"""

from __future__ import annotations

import os

__all__ = ["one_blas_thread"]

USER_SETTINGS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread() -> bool:
    """Limit this process's BLAS (and the workers it forks) to one thread; True when the limit was set."""
    if any(name in os.environ for name in USER_SETTINGS):
        return False
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return False
    threadpool_limits(1, user_api="blas")
    return True
