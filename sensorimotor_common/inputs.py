"""Checks of every message a node receives, written once (no ROS imports at module level).

Three mechanisms, used by every node for every subscription:

:class:`Field` / :func:`check_record`
    The fields a node reads from a decoded message, each with its kind and limits, checked
    before anything is used: a missing field, a wrong type (a list or null where a number
    belongs, a stamp as a string, a bool where an integer belongs), NaN or inf, a number
    outside its range (``1e30``, ``10**30``), an oversized array or string all raise
    :class:`BadField` naming the field.  Records are read by attribute from a typed ROS
    message (dotted names for nested fields) or by key from a mapping (a record handed over
    in-process), so one table checks both; other fields are not read.
:class:`StampGuard`
    A received stamp more than the node's ``stamp_tolerance`` (s) ahead of its clock, or on
    sim time also behind it, is rejected with a throttled warning and never adopted as the
    "last stamp" of its stream; duplicates and stamps older than the stream's last are
    dropped.  While the node's sim clock has not started (no ``/clock`` yet) a stamp cannot
    be judged; one adopted then and found far from the clock once it runs is forgotten.
    :meth:`StampGuard.reset` (the node's ``~/reset``) forgets every stream's last stamp.
:func:`guarded`
    Wraps a subscription callback: decode, check, hand over; a bad message is dropped with a
    throttled warning naming the topic and the field, and an exception raised while using a
    message is a throttled warning too, never the end of the node.  Either is counted as
    rejected (by topic and field) in the node's ``/diagnostics``.

:class:`FirstInputHold` holds a node's first input until its reliable answer's publisher has
its expected subscribers (a reliable message sent before a subscriber matched never reaches
it), retried on a wall-clock timer.

:class:`Warnings` counts warnings per kind (tests and the nodes' exit lines read the counts)
and throttles each kind on its own child logger.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import math
from numbers import Integral, Real

import numpy as np

INT64_MAX = 2 ** 63 - 1
WARN_PERIOD = 5.0   # s between repeats of one kind of throttled warning
KINDS = ('int', 'float', 'bool', 'str', 'stamp', 'int_array', 'float_array')
_MISSING = object()


class BadField(ValueError):
    """A received message whose field ``field`` cannot be used (the message says why)."""

    def __init__(self, field: str, problem: str):
        self.field = field
        super().__init__(f'field {field!r} {problem}')


@dataclass(frozen=True)
class Field:
    """One field a node reads from a received message.

    ``name``: field name, dotted for nested fields (``header.stamp``); ``kind``: one of
    :data:`KINDS` (``stamp``: integer nanoseconds, or an object with ``sec`` / ``nanosec``);
    ``minimum`` / ``maximum``: inclusive limits (of each element for arrays; ints default to
    [-2**63, 2**63 - 1], stamps to [0, 2**63 - 1]); ``required``: a missing field is bad
    (else its value is ``default``); ``nullable``: null (None) is allowed, and for floats NaN
    (both read as NaN); ``choices``: allowed values; ``max_length``: of a string or array.
    """

    name: str
    kind: str
    minimum: float | None = None
    maximum: float | None = None
    required: bool = True
    nullable: bool = False
    choices: tuple = ()
    max_length: int | None = None
    default: object = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f'Field {self.name!r}: kind must be one of {KINDS}, '
                             f'got {self.kind!r}')

    def check(self, value):
        """The checked value (ints as int, floats as float, arrays as numpy); BadField."""
        if value is None or (self.nullable and self.kind == 'float'
                             and isinstance(value, float) and math.isnan(value)):
            if not self.nullable:
                raise BadField(self.name, f'must be {self._what()}, got null')
            return float('nan') if self.kind == 'float' else None
        kind = self.kind
        if kind == 'bool':
            if not isinstance(value, (bool, np.bool_)):
                raise BadField(self.name, f'must be true or false, got {_show(value)}')
            return bool(value)
        if kind == 'str':
            if not isinstance(value, str):
                raise BadField(self.name, f'must be a string, got {_show(value)}')
            if self.max_length is not None and len(value) > self.max_length:
                raise BadField(self.name, f'is longer than {self.max_length} characters')
            return self._choice(value)
        if kind in ('int', 'stamp'):
            if kind == 'stamp' and not isinstance(value, (Integral, bool)) \
                    and hasattr(value, 'sec') and hasattr(value, 'nanosec'):
                sec, nsec = value.sec, value.nanosec
                if not (_is_int(sec) and _is_int(nsec) and 0 <= int(nsec) < 10 ** 9):
                    raise BadField(self.name, 'must be a stamp with integer sec and '
                                   'nanosec in [0, 1e9)')
                value = int(sec) * 10 ** 9 + int(nsec)
            if not _is_int(value):
                raise BadField(self.name, f'must be an integer, got {_show(value)}')
            value = int(value)
            lo = self.minimum if self.minimum is not None else (0 if kind == 'stamp'
                                                                else -INT64_MAX - 1)
            hi = self.maximum if self.maximum is not None else INT64_MAX
            self._range(value, lo, hi)
            return self._choice(value)
        if kind == 'float':
            if not _is_real(value):
                raise BadField(self.name, f'must be a number, got {_show(value)}')
            value = float(value)
            if not math.isfinite(value):
                raise BadField(self.name, f'must be finite, got {value}')
            self._range(value, self.minimum, self.maximum)
            return self._choice(value)
        # arrays
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, '__len__'):
            raise BadField(self.name, f'must be a list of numbers, got {_show(value)}')
        if self.max_length is not None and len(value) > self.max_length:
            raise BadField(self.name, f'has {len(value)} entries, more than {self.max_length}')
        want_int = kind == 'int_array'
        items = list(value) if not isinstance(value, np.ndarray) else value.tolist()
        for i, item in enumerate(items):
            if not (_is_int(item) if want_int else _is_real(item)):
                raise BadField(self.name, f'entry {i} must be '
                               f'{"an integer" if want_int else "a number"}, got {_show(item)}')
        arr = np.asarray(items, dtype=np.int64 if want_int else np.float64) if items else \
            np.zeros(0, np.int64 if want_int else np.float64)
        if not want_int and arr.size and not np.all(np.isfinite(arr)):
            raise BadField(self.name, 'must hold finite numbers only')
        if arr.size:
            if self.minimum is not None and arr.min() < self.minimum:
                raise BadField(self.name, f'has an entry {arr.min()} below {self.minimum}')
            if self.maximum is not None and arr.max() > self.maximum:
                raise BadField(self.name, f'has an entry {arr.max()} above {self.maximum}')
        return arr

    def _what(self) -> str:
        return {'int': 'an integer', 'stamp': 'a stamp', 'float': 'a number',
                'bool': 'true or false', 'str': 'a string'}.get(self.kind, 'a list')

    def _range(self, value, lo, hi):
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            span = f'[{_num(lo)}, {_num(hi)}]'
            raise BadField(self.name, f'must lie in {span}, got {_show(value)}')

    def _choice(self, value):
        if self.choices and value not in self.choices:
            raise BadField(self.name, f'must be one of {", ".join(map(repr, self.choices))}, '
                           f'got {_show(value)}')
        return value


def _is_int(x) -> bool:
    return isinstance(x, (Integral, np.integer)) and not isinstance(x, (bool, np.bool_))


def _is_real(x) -> bool:
    return isinstance(x, (Real, np.floating, np.integer)) and not isinstance(x, (bool, np.bool_))


def _num(x) -> str:
    if x is None:
        return '...'
    return f'{x:g}' if isinstance(x, float) else str(x)


def _show(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + '...'


def _get(record, path: str):
    value = record
    for part in path.split('.'):
        if isinstance(value, Mapping):
            value = value.get(part, _MISSING)
        else:
            value = getattr(value, part, _MISSING)
        if value is _MISSING:
            return _MISSING
    return value


def check_record(record, fields) -> dict:
    """``{field name: checked value}`` of ``record`` (a mapping or a message object) for
    every :class:`Field` of ``fields``; :class:`BadField` naming the first bad one."""
    if record is None or isinstance(record, (str, bytes, list, tuple, Real)):
        raise BadField('(message)', f'must be an object with fields, got {_show(record)}')
    out = {}
    for f in fields:
        value = _get(record, f.name)
        if value is _MISSING:
            if f.required:
                raise BadField(f.name, 'is missing')
            out[f.name] = f.default
            continue
        out[f.name] = f.check(value)
    return out


class Warnings(dict):
    """``{kind: count}`` of a node's warnings; :meth:`warn` logs each kind throttled to one
    line per ``period`` s on its own child logger (rclpy throttles per logger and call
    site, so kinds do not silence each other).  A warning given with ``rejected=reason``
    is an input the node dropped: it is also counted under ``reason`` in the node's
    ``/diagnostics`` (its ``diagnostics`` attribute, a
    :class:`~sensorimotor_common.diagnostics.NodeDiagnostics`, once it has one)."""

    def __init__(self, node, period: float = WARN_PERIOD):
        super().__init__()
        self._node = node
        self._period = float(period)
        self._loggers = {}

    def warn(self, kind: str, text: str, error: bool = False, rejected: str | None = None):
        self[kind] = self.get(kind, 0) + 1
        if rejected is not None:
            diagnostics = getattr(self._node, 'diagnostics', None)
            if diagnostics is not None:
                diagnostics.rejected(rejected)
        logger = self._loggers.get(kind)
        if logger is None:
            child = ''.join(c if c.isalnum() or c == '_' else '_' for c in kind).strip('_')
            logger = self._loggers[kind] = self._node.get_logger().get_child(child or 'input')
        (logger.error if error else logger.warning)(text, throttle_duration_sec=self._period)


class StampGuard:
    """The received-stamp guard of one node (see the module docstring).

    ``node``: the rclpy node (its clock and its ``stamp_tolerance`` parameter, declared by
    :func:`sensorimotor_common.parameters.declare` on every node); ``warnings``: the node's
    :class:`Warnings`.
    """

    def __init__(self, node, warnings: Warnings, tolerance_s: float | None = None):
        self._node = node
        self._warnings = warnings
        if tolerance_s is None:
            tolerance_s = float(node.get_parameter('stamp_tolerance').value) \
                if node.has_parameter('stamp_tolerance') else 10.0
        self.tolerance_ns = int(round(float(tolerance_s) * 1e9))
        self._last = {}

    def _clock(self):
        """(now ns or None when the clock has not started, on sim time)."""
        clock = self._node.get_clock()
        now = clock.now().nanoseconds
        sim = bool(getattr(clock, 'ros_time_is_active', False))
        return (None if sim and now == 0 else now), sim

    def last(self, stream: str):
        """The last accepted stamp of ``stream`` (ns), or None."""
        return self._last.get(stream)

    def check(self, stream: str, ns, monotonic: bool = True) -> bool:
        """True when a message of ``stream`` stamped ``ns`` may be used (and, with
        ``monotonic``, its stamp becomes the stream's last); else False with a warning."""
        if not _is_int(ns) or not 0 <= int(ns) <= INT64_MAX:
            self._warnings.warn('stamp', f'{stream}: stamp {_show(ns)} is not a time: dropped.',
                                rejected=f'{stream}: stamp not a time')
            return False
        ns = int(ns)
        now, sim = self._clock()
        tol = self.tolerance_ns
        if tol > 0 and now is not None:
            for off, where in ((ns - now, 'ahead of the clock'),
                               (now - ns if sim else 0, 'behind the sim clock')):
                if off > tol:
                    self._warnings.warn('stamp_clock', f'{stream}: stamp {ns * 1e-9:.3f} s is '
                                        f'{off * 1e-9:.3g} s {where} ({now * 1e-9:.3f} s; '
                                        f'stamp_tolerance {tol * 1e-9:g} s): dropped.',
                                        rejected=f'{stream}: stamp {where}')
                    return False
            last = self._last.get(stream)
            if last is not None and last - now > tol:
                # adopted before the clock ran, and far ahead of it: never a floor
                del self._last[stream]
        if not monotonic:
            return True
        last = self._last.get(stream)
        if last is not None and ns <= last:
            kind = 'Duplicate' if ns == last else 'Out-of-order'
            self._warnings.warn('stamp', f'{kind} {stream} stamp {ns * 1e-9:.3f} s (last '
                                f'{last * 1e-9:.3f} s): dropped.',
                                rejected=f'{stream}: {kind.lower()} stamp')
            return False
        self._last[stream] = ns
        return True

    def reset(self) -> None:
        """Forget every stream's last stamp (the node's ``~/reset``)."""
        self._last.clear()


def guarded(warnings: Warnings, topic_name: str, handler, decode=None, fields=None):
    """A subscription callback for ``topic_name``: ``decode(msg)`` (default: the message
    itself), :func:`check_record` against ``fields`` (if given), then ``handler(record)``.
    A message that fails decoding or checking (or whose handler raises :class:`BadField`)
    is dropped with a throttled warning naming the field; any other exception from
    ``handler`` is a throttled error; the node keeps running."""
    def reject(exc):
        field = getattr(exc, 'field', None)
        warnings.warn(f'bad {topic_name}', f'Bad message on {topic_name}: {exc}; dropped.',
                      rejected=f'{topic_name}: bad field {field}' if field
                      else f'{topic_name}: malformed')

    def callback(msg):
        try:
            record = decode(msg) if decode is not None else msg
            if fields is not None:
                record = check_record(record, fields)
        except (ValueError, TypeError, AttributeError, OverflowError) as exc:
            reject(exc)
            return
        try:
            handler(record)
        except BadField as exc:          # a handler that checks fields itself
            reject(exc)
        except Exception as exc:  # noqa: BLE001 - one message never ends the node
            warnings.warn(f'failed {topic_name}', f'A message on {topic_name} could not be '
                          f'used ({type(exc).__name__}: {str(exc)[:200]}); dropped.', error=True,
                          rejected=f'{topic_name}: failed')
    return callback


class FirstInputHold:
    """The first input of a node, held until ``publisher`` has ``wanted`` subscribers.

    ``hold(msg)`` keeps the message (True) while subscribers are missing; ``release()``, on a
    wall-clock timer (in lockstep, sim time stands still until the first answer), hands it
    to ``handler`` once they matched, or logs a throttled line of how many are missing.
    ``what``: the answer's name in that line (e.g. 'command').
    """

    def __init__(self, node, publisher, wanted: int, handler, what: str,
                 period: float = 5.0):
        self._node, self._pub, self.wanted = node, publisher, int(wanted)
        self._handler, self._what, self._period = handler, what, period
        self.held = None

    def missing(self) -> int:
        """Subscribers the publisher still lacks."""
        return max(0, self.wanted - self._pub.get_subscription_count())

    def hold(self, msg) -> bool:
        """Keep ``msg`` (True) when subscribers are missing."""
        if self.missing():
            self.held = msg
            return True
        return False

    def release(self):
        """Hand the held message over once every subscriber matched."""
        if self.held is None:
            return
        if self.missing():
            self._node.get_logger().info(
                f'Waiting for {self.missing()} more {self._pub.topic_name} subscriber(s) '
                f'before the first {self._what}.', throttle_duration_sec=self._period)
            return
        held, self.held = self.held, None
        self._handler(held)
