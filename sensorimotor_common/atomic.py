"""Atomic file writing for models, reports and bag metadata (no ROS imports).

    with atomic_open(path, 'wb') as fh:
        np.savez(fh, **arrays)

writes into a temporary file in the target's folder; on a clean exit the file is flushed,
fsynced and ``os.replace``-d onto ``path``, so a reader (or a crash) sees the old file or the
new one, never half of one; on an error the temporary file is removed and ``path`` is untouched.
"""
from __future__ import annotations

from contextlib import contextmanager
import os
import tempfile


@contextmanager
def atomic_open(path, mode: str = 'wb', encoding: str | None = None):
    """A file object to write ``path`` atomically; ``mode`` is ``'wb'`` or ``'w'``."""
    if mode not in ('wb', 'w'):
        raise ValueError(f"atomic_open writes with mode 'wb' or 'w', got {mode!r}")
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix='.' + os.path.basename(path) + '.', suffix='.tmp',
                               dir=folder)
    try:
        with os.fdopen(fd, mode, encoding=encoding or ('utf-8' if mode == 'w' else None)) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
