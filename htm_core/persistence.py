"""One-file, versioned, pickle-free model state (``.npz``), written atomically.

Layout of a file: a ``__header__`` entry holding UTF-8 JSON in a ``uint8`` array::

    {"format": "htm_core", "kind": <str>, "version": <int>, "config": <JSON object>}

and any number of named numeric (or fixed-width bytes) arrays.  Loading uses
``numpy.load(..., allow_pickle=False)``, so object arrays can neither be written nor read.

Writing goes through :func:`sensorimotor_common.atomic.atomic_open` (a temporary file in the
same directory, flushed and fsynced, ``os.replace``-d over the target, the directory fsynced;
the permissions a plain write gives), so a crash leaves either the old file or the new one.
An existing file of another kind or version (or one that is not a state file at all) is
never replaced unless ``overwrite=True``; a failed load never touches the file.
"""
from __future__ import annotations

import json
import os
import zipfile
from typing import Mapping

import numpy as np

from sensorimotor_common.atomic import atomic_open

__all__ = ['FORMAT', 'save_state', 'load_state', 'read_header', 'json_to_array',
           'array_to_json']

FORMAT = 'htm_core'
_HEADER = '__header__'


def json_to_array(obj) -> np.ndarray:
    """JSON text of ``obj`` as a ``uint8`` array."""
    return np.frombuffer(json.dumps(obj, sort_keys=True).encode('utf-8'), dtype=np.uint8).copy()


def array_to_json(arr):
    """Inverse of :func:`json_to_array`."""
    try:
        return json.loads(np.asarray(arr, dtype=np.uint8).tobytes().decode('utf-8'))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f'corrupt JSON entry: {exc}') from None


def _check_arrays(arrays: Mapping[str, np.ndarray]) -> dict:
    out = {}
    for name, arr in arrays.items():
        if not isinstance(name, str) or not name or name == _HEADER:
            raise ValueError(f'bad array name {name!r}')
        a = np.asarray(arr)
        if a.dtype.kind not in 'biufcS':
            raise ValueError(f'array {name!r} has dtype {a.dtype}: only numeric, bool or '
                             'bytes arrays can be stored (no pickle)')
        out[name] = a
    return out


def read_header(path) -> dict:
    """The header of a state file; ValueError if ``path`` is not one."""
    path = os.fspath(path)
    try:
        npz = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f'{path}: not a readable {FORMAT} state file ({exc})') from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise ValueError(f'{path}: not an {FORMAT} state file (a bare .npy array)')
    with npz:
        if _HEADER not in npz.files:
            raise ValueError(f'{path}: not an {FORMAT} state file (no header)')
        try:
            header = array_to_json(npz[_HEADER])
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise ValueError(f'{path}: corrupt {FORMAT} state file ({exc})') from None
    if not isinstance(header, dict) or header.get('format') != FORMAT:
        raise ValueError(f'{path}: not an {FORMAT} state file')
    return header


def save_state(path, kind: str, version: int, config, arrays: Mapping[str, np.ndarray],
               overwrite: bool = False) -> None:
    """Write one state file atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Target file (conventionally ``*.npz``; no suffix is added).
    kind : str
        What the file holds, e.g. ``'HTMModel'``.
    version : int
        Version of that kind's layout.
    config : JSON-able object
        Everything needed to rebuild the object before its arrays are restored.
    arrays : mapping of name -> array
        Numeric / bool / bytes arrays.
    overwrite : bool
        Replace an existing file even if it is of another kind or version (or unreadable).

    Raises
    ------
    ValueError
        On an object array, or when ``path`` exists with another kind/version and
        ``overwrite`` is False.
    """
    path = os.fspath(path)
    data = _check_arrays(arrays)
    if os.path.exists(path) and not overwrite:
        try:
            old = read_header(path)
        except ValueError as exc:
            raise ValueError(f'refusing to overwrite {path}: {exc}; pass overwrite=True') \
                from None
        if old.get('kind') != kind or old.get('version') != version:
            raise ValueError(f'refusing to overwrite {path}: it holds kind '
                             f'{old.get("kind")!r} version {old.get("version")}, not {kind!r} '
                             f'version {version}; pass overwrite=True')
    header = {'format': FORMAT, 'kind': kind, 'version': int(version), 'config': config}
    data[_HEADER] = json_to_array(header)
    with atomic_open(path, 'wb') as fh:
        np.savez(fh, **data)


def load_state(path, kind: str, version: int):
    """Read a state file written by :func:`save_state`.

    Returns
    -------
    (config, arrays) : (JSON object, dict of name -> ndarray)

    Raises
    ------
    ValueError
        If the file is missing, unreadable, not a state file, or of another kind or version.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f'{path}: no such file')
    header = read_header(path)
    if header.get('kind') != kind:
        raise ValueError(f'{path}: holds kind {header.get("kind")!r}, expected {kind!r}')
    if header.get('version') != version:
        raise ValueError(f'{path}: {kind} version {header.get("version")}, this code reads '
                         f'version {version}')
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files if name != _HEADER}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f'{path}: corrupt state file ({exc})') from None
    return header.get('config'), arrays
