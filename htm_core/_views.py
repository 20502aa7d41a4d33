"""Read-only accessors of the HTM classes' flat state arrays, written once.

``ArrayView('_bf')`` is a property that returns a read-only view of the instance's ``_bf``
array (with ``count=``: its first ``_ctr[count]`` entries, the live part of a pool);
``Counter(C_PAM)`` one that returns the instance's counter ``_ctr[C_PAM]`` as an int;
``Attribute('_cfg')`` one that returns the attribute itself.  :class:`ColumnCells` gives the
TM configurations their ``cell_count``.
"""
from __future__ import annotations

import numpy as np

__all__ = ['ArrayView', 'Attribute', 'ColumnCells', 'Counter', 'read_only']


def read_only(a: np.ndarray) -> np.ndarray:
    """A view of ``a`` that cannot be written through."""
    v = a.view()
    v.flags.writeable = False
    return v


class _ReadOnly:
    """A data descriptor that cannot be set (as a property without a setter)."""

    def __set_name__(self, owner, name):
        self.public = name

    def __set__(self, obj, value):
        raise AttributeError(f"property '{self.public}' of '{type(obj).__name__}' object has "
                             'no setter')


class ArrayView(_ReadOnly):
    """A property: a read-only view of the array attribute ``name`` (or of its first
    ``_ctr[count]`` entries)."""

    def __init__(self, name: str, doc: str = '', count: int | None = None):
        self.name, self.count, self.__doc__ = name, count, doc

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        a = getattr(obj, self.name)
        return read_only(a if self.count is None else a[:obj._ctr[self.count]])


class Counter(_ReadOnly):
    """A property: the state counter ``_ctr[index]`` as an int."""

    def __init__(self, index: int, doc: str = ''):
        self.index, self.__doc__ = index, doc

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return int(obj._ctr[self.index])


class Attribute(_ReadOnly):
    """A property: the instance's attribute ``name`` (read-only from outside)."""

    def __init__(self, name: str, doc: str = ''):
        self.name, self.__doc__ = name, doc

    def __get__(self, obj, owner=None):
        return self if obj is None else getattr(obj, self.name)


class ColumnCells:
    """Mixin of the Temporal Memory configurations (``column_count``, ``cells_per_column``)."""

    @property
    def cell_count(self) -> int:
        """Cells in all: columns x cells per column."""
        return self.column_count * self.cells_per_column
