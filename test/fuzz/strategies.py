"""Hypothesis strategies for malformed input of every kind: wrong types, missing and extra
fields, NaN and inf, huge and negative numbers and stamps, empty and oversized arrays and
strings, truncated and garbled text."""
import json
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


def far_stamps():
    """Stamps that must never be used: not integers, negative, beyond int64, or far (a
    million seconds and more) from now."""
    now = time.time_ns()
    return (st.sampled_from([-1, -10 ** 9, 2 ** 63, 10 ** 30, 9 * 10 ** 18, now + 10 ** 15,
                             now + 10 ** 18])
            | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8)
            | st.none() | st.booleans() | st.lists(st.integers(), max_size=3))


@st.composite
def mangled_records(draw, good: dict, stamp_key: str = 'stamp_ns'):
    """The JSON text of ``good`` with one or more fields broken (replaced, removed,
    oversized), extra fields, a broken stamp, or text that is not a JSON object at all."""
    kind = draw(st.sampled_from(['field', 'fields', 'missing', 'extra', 'stamp', 'text',
                                 'truncated', 'nan_token', 'oversized', 'not_object']))
    rec = dict(good)
    keys = sorted(rec)
    if kind == 'field':
        rec[draw(st.sampled_from(keys))] = draw(JSON_VALUES)
    elif kind == 'fields':
        for key in draw(st.lists(st.sampled_from(keys), min_size=2, max_size=len(keys))):
            rec[key] = draw(JSON_VALUES)
    elif kind == 'missing':
        for key in draw(st.lists(st.sampled_from(keys), min_size=1, max_size=3)):
            rec.pop(key, None)
        rec.pop(stamp_key, None)
    elif kind == 'extra':
        rec.update(draw(st.dictionaries(st.text(max_size=6), JSON_VALUES, min_size=1,
                                        max_size=4)))
        rec[stamp_key] = draw(far_stamps())
    elif kind == 'stamp':
        rec[stamp_key] = draw(far_stamps())
    elif kind == 'oversized':
        rec[draw(st.sampled_from(keys))] = draw(OVERSIZED)
    elif kind == 'text':
        return draw(st.text(max_size=64))
    elif kind == 'not_object':
        return json.dumps(draw(st.lists(JSON_VALUES, max_size=3) | SCALARS))
    text = json.dumps(rec)
    if kind == 'truncated':
        return text[:draw(st.integers(0, max(0, len(text) - 1)))]
    if kind == 'nan_token':
        key = draw(st.sampled_from([k for k in keys if isinstance(good[k], float)] or keys))
        token = draw(st.sampled_from(['NaN', 'Infinity', '-Infinity', '1e400']))
        return text.replace(f'"{key}": {json.dumps(good[key])}', f'"{key}": {token}')
    return text
