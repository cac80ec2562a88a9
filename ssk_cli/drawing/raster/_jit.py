"""numba's ``njit`` with its on-disk cache where one can be written, without it otherwise.

``cache=True`` saves each kernel's machine code beside its module (``__pycache__``) or, when
that is not writable, in the user's cache directory (``$NUMBA_CACHE_DIR``, else
``$XDG_CACHE_HOME``/``~/.cache``/numba), so only the first run ever compiles (~20 s for the
raster kernels). When neither can be written numba refuses to decorate (RuntimeError: no
cache locator); the kernels are then compiled on each run, silently, rather than failing.
"""

from __future__ import annotations


def njit_cached(func):
    """``numba.njit(cache=True)(func)``, or ``numba.njit(func)`` where no cache can be written."""
    from numba import njit

    try:
        return njit(cache=True)(func)
    except RuntimeError:  # no writable cache directory anywhere numba looks
        return njit(func)
