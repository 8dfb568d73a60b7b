"""The one place where numba options are chosen.

Every kernel is decorated with :func:`jit`. ``cache=True`` keeps compiled code
between runs; setting ``NUMBA_DISABLE_JIT=1`` runs the same kernels as plain
Python (used to test and debug them).
"""

from __future__ import annotations

import numba

#: Decorator for all kernels of vibrocapsule.
jit = numba.njit(cache=True, nogil=True, error_model="numpy")
