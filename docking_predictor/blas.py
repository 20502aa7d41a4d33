"""Thread count of numpy's OpenBLAS, set at run time (no threadpoolctl in this install).

Why: the docking training multiplies small matrices (a demonstration is ~17 steps of a
1000-cell cube).  OpenBLAS starts its worker threads for each such product; on this 2-core
machine shared with other jobs the threads wait for each other and one Elman epoch at
N_h = 200 took 2.6 s with the default thread count against 0.11 s with one thread (measured,
load average ~0.7).  ``OPENBLAS_NUM_THREADS=1`` in the environment would do the same but only
works before numpy is imported; :func:`set_blas_threads` works at any time through the library's
own ``openblas_set_num_threads`` (found among the loaded shared objects).
"""
from __future__ import annotations

import contextlib
import ctypes

_SETTERS = ('scipy_openblas_set_num_threads64_', 'scipy_openblas_set_num_threads_64_',
            'openblas_set_num_threads64_', 'openblas_set_num_threads')
_GETTERS = ('scipy_openblas_get_num_threads64_', 'scipy_openblas_get_num_threads_64_',
            'openblas_get_num_threads64_', 'openblas_get_num_threads')


def _openblas():
    """(set, get) functions of the OpenBLAS numpy loaded, or None when there is none."""
    import numpy  # noqa: F401 - loads the library
    try:
        with open('/proc/self/maps', encoding='utf-8') as fh:
            paths = sorted({f[-1] for f in (line.split() for line in fh)
                            if len(f) >= 6 and 'openblas' in f[-1].lower() and '.so' in f[-1]})
    except OSError:
        return None
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        setter = next((getattr(lib, n) for n in _SETTERS if hasattr(lib, n)), None)
        getter = next((getattr(lib, n) for n in _GETTERS if hasattr(lib, n)), None)
        if setter is not None and getter is not None:
            getter.restype = ctypes.c_int
            return setter, getter
    return None


def blas_threads() -> int | None:
    """OpenBLAS's current thread count (None when numpy does not use OpenBLAS here)."""
    fns = _openblas()
    return None if fns is None else int(fns[1]())


def set_blas_threads(n: int) -> int | None:
    """Set OpenBLAS's thread count; returns the previous one (None: nothing to set)."""
    if int(n) < 1:
        raise ValueError(f'thread count must be >= 1, got {n!r}')
    fns = _openblas()
    if fns is None:
        return None
    previous = int(fns[1]())
    fns[0](ctypes.c_int(int(n)))
    return previous


@contextlib.contextmanager
def blas_threads_limited(n: int = 1):
    """Context manager: OpenBLAS on ``n`` threads inside, the previous count restored after."""
    previous = set_blas_threads(n)
    try:
        yield previous
    finally:
        if previous is not None:
            set_blas_threads(previous)
