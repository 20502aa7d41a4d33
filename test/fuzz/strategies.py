"""Hypothesis strategies for malformed input of every kind: typed ROS messages with hostile
values of each field's type (NaN and inf, integer extremes, huge and negative stamps, empty and
oversized arrays and strings), and for files: wrong types, missing and extra fields, truncated
and garbled text."""
import math
import time

from hypothesis import strategies as st

HUGE_INTS = st.sampled_from([-2 ** 63 - 1, -2 ** 31, -1, 2 ** 31, 2 ** 32, 2 ** 53 + 1,
                             2 ** 63 - 1, 2 ** 63, 10 ** 30, -10 ** 30])
BAD_FLOATS = st.sampled_from([math.nan, math.inf, -math.inf, 1e30, -1e30, 1e308, -0.0,
                              5e-324, 1e-30])
SCALARS = (st.none() | st.booleans() | st.integers() | HUGE_INTS
           | st.floats(allow_nan=True, allow_infinity=True) | BAD_FLOATS
           | st.text(max_size=12) | st.sampled_from(['', 'NaN', 'Infinity', '1e30', '0x10']))
JSON_VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=6), inner, max_size=4),
                           max_leaves=8)
OVERSIZED = st.sampled_from([list(range(5000)), 'x' * 100000, [[[]]] * 3000])


# --- typed ROS messages -----------------------------------------------------------------------
# rclpy keeps every field of a typed message within its type, so what reaches a node is each
# type's hostile values: NaN, inf and huge floats, the extremes of each integer type, empty,
# huge and odd strings, empty and oversized arrays.
INT_TYPES = {'int8': 8, 'int16': 16, 'int32': 32, 'int64': 64}
UINT_TYPES = {'uint8': 8, 'byte': 8, 'octet': 8, 'char': 8, 'uint16': 16, 'uint32': 32,
              'uint64': 64}
OVERSIZED_LENGTH = 5000


def _integers(bits: int, signed: bool):
    lo, hi = (-2 ** (bits - 1), 2 ** (bits - 1) - 1) if signed else (0, 2 ** bits - 1)
    extremes = sorted({lo, hi, 0, 1, min(hi, 2 ** 31 - 1), max(lo, -1) if signed else 1})
    return st.sampled_from(extremes) | st.integers(lo, hi)


def scalar_values(type_name: str):
    """Hostile values of one scalar ROS field type (``double``, ``uint32``, ``string``...)."""
    if type_name in ('double', 'float64'):
        return BAD_FLOATS | st.floats(allow_nan=True, allow_infinity=True)
    if type_name in ('float', 'float32'):
        return st.sampled_from([math.nan, math.inf, -math.inf, 3e38, -3e38, 1e-45]) | \
            st.floats(width=32, allow_nan=True, allow_infinity=True)
    if type_name == 'boolean':
        return st.booleans()
    if type_name in INT_TYPES:
        return _integers(INT_TYPES[type_name], True)
    if type_name in UINT_TYPES:
        return _integers(UINT_TYPES[type_name], False)
    if type_name.startswith(('string', 'wstring')):
        return (st.text(max_size=12) | st.sampled_from(['', 'x' * 10000, 'nan', '\x00', '{}'])
                | st.text(alphabet=st.characters(codec='utf-8'), max_size=4))
    raise ValueError(f'no strategy for the ROS type {type_name!r}')


def _message_class(type_name: str):
    import importlib
    package, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def _is_message(type_name: str) -> bool:
    return '/' in type_name and not type_name.startswith(('sequence<', 'string<'))


def field_values(type_name: str):
    """Hostile values of any ROS field type: scalars, sequences (bounded or not), fixed
    arrays and nested messages (default ones, or mangled)."""
    if type_name.startswith('sequence<'):
        inner = type_name[len('sequence<'):-1].rsplit(',', 1)[0].strip()
        if inner in ('uint8', 'octet', 'byte'):
            return st.binary(max_size=64) | st.just(b'\x00' * OVERSIZED_LENGTH)
        element = field_values(inner)
        # many entries, each small (a 5000-entry array of 10 kB strings is 50 MB on the wire)
        small = st.sampled_from(['', 'x', 'elbow']) if inner.startswith('string') else element
        oversized = st.builds(lambda v: [v] * OVERSIZED_LENGTH, small)
        return st.lists(element, max_size=4) | oversized
    if '[' in type_name and type_name.endswith(']'):
        inner, n = type_name[:-1].split('[')
        return st.lists(field_values(inner), min_size=int(n), max_size=int(n))
    if _is_message(type_name):
        cls = _message_class(type_name)
        return st.just(cls()).map(lambda m: m) | mangled_messages(cls())
    return scalar_values(type_name)


def leaf_fields(msg, prefix: str = '') -> list:
    """(dotted path, ROS type) of every field of ``msg``, nested messages opened."""
    out = []
    for name, type_name in msg.get_fields_and_field_types().items():
        path = f'{prefix}{name}'
        if _is_message(type_name):
            out += leaf_fields(getattr(msg, name), path + '.')
        else:
            out.append((path, type_name))
    return out


def set_field(msg, path: str, value) -> None:
    """Set the dotted field ``path`` of ``msg``."""
    *parents, last = path.split('.')
    for part in parents:
        msg = getattr(msg, part)
    setattr(msg, last, value)


@st.composite
def mangled_messages(draw, good, fields=None, max_changes: int = 3):
    """A copy of the typed message ``good`` with one to ``max_changes`` of its fields (all
    of them by default, else the dotted paths of ``fields``) set to hostile values of their
    type."""
    import copy
    msg = copy.deepcopy(good)
    paths = [(p, t) for p, t in leaf_fields(good) if fields is None or p in fields]
    for path, type_name in draw(st.lists(st.sampled_from(paths), min_size=1,
                                         max_size=min(max_changes, len(paths)),
                                         unique=True)):
        set_field(msg, path, draw(field_values(type_name)))
    return msg


def far_stamp_fields():
    """(sec, nanosec) of stamps a node must never adopt: negative, or years from now."""
    return st.sampled_from([(-1, 0), (-2 ** 31, 0), (2 ** 31 - 1, 999_999_999),
                            (int(time.time()) + 10 ** 7, 0), (2 ** 31 - 1, 0)])
