"""Every node's ``/diagnostics``, written once: one ``diagnostic_msgs/DiagnosticArray`` at 1 Hz.

A node adopts it in a few lines::

    from sensorimotor_common.diagnostics import NodeDiagnostics
    self.diagnostics = NodeDiagnostics(self)                # publishes at 1 Hz (steady clock)
    self.diagnostics.set_model(learning=False, source=model_dir)
    ...
    self.diagnostics.received('camera')                     # an input message came in
    self.diagnostics.rejected('frame of the wrong size')    # an input was dropped, and why
    with self.diagnostics.step():                           # times one step of the core
        ...
    self.diagnostics.set_value('trials', 3)                 # any figure of the node
    # NodeDiagnostics(self, update=fn): fn() runs before each publication (costly figures)

The status is named by the node's fully qualified name (``/robot2/sim_bridge``, so two graphs
in two namespaces stay apart) and carries, as ``KeyValue`` pairs: step time median and worst
(ms, over the steps of the last ``window`` s), steps in total, the rate (Hz) of each input,
the rejected inputs by reason (in total), the model state (learning on/off, loaded from
where) and the node's own values.  Level: ERROR while :meth:`set_error` holds a message (e.g.
a model that failed to load), WARN when inputs were rejected within the last ``window`` s or
:meth:`set_warning` holds one, else OK; the message says why.  The array goes to the absolute
``/diagnostics`` (what ``diagnostic_aggregator`` and ``rqt_robot_monitor`` read).  The timer
runs on the steady clock: a lockstep graph whose sim time stands still still reports.  Pure
bookkeeping is in :class:`DiagnosticsCore` (no ROS), tested on its own.
"""
from __future__ import annotations

from collections import deque
from contextlib import contextmanager
import math
import time

DIAGNOSTICS_TOPIC = '/diagnostics'
OK, WARN, ERROR = 0, 1, 2          # diagnostic_msgs/DiagnosticStatus levels (bytes on the wire)
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR'}


def _text(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else f'{value:.6g}'
    return str(value)


class DiagnosticsCore:
    """The figures behind one node's status; ``now`` is a monotonic clock in s."""

    def __init__(self, window: float = 5.0, now=time.monotonic):
        self.window = float(window)
        self._now = now
        self._steps = deque()              # (t, seconds) of the last window
        self.steps = 0
        self._inputs = {}                  # name -> deque of arrival times (last window)
        self.inputs = {}                   # name -> total count
        self.rejections = {}               # reason -> total count
        self._recent_rejections = deque()  # (t, reason)
        self.values = {}
        self.model = {}
        self.error = ''
        self.warning = ''

    def _trim(self, box, t):
        while box and box[0][0] < t - self.window:
            box.popleft()

    def add_step(self, seconds: float):
        t = self._now()
        self._steps.append((t, float(seconds)))
        self.steps += 1
        self._trim(self._steps, t)

    def add_input(self, name: str):
        t = self._now()
        box = self._inputs.setdefault(name, deque())
        box.append((t, None))
        self.inputs[name] = self.inputs.get(name, 0) + 1
        self._trim(box, t)

    def add_rejection(self, reason: str):
        t = self._now()
        self.rejections[reason] = self.rejections.get(reason, 0) + 1
        self._recent_rejections.append((t, reason))
        self._trim(self._recent_rejections, t)

    def step_times(self) -> tuple[float, float]:
        """(median, worst) step time in s over the window; NaN without steps."""
        self._trim(self._steps, self._now())
        if not self._steps:
            return math.nan, math.nan
        times = sorted(s for _, s in self._steps)
        n = len(times)
        median = times[n // 2] if n % 2 else 0.5 * (times[n // 2 - 1] + times[n // 2])
        return median, times[-1]

    def input_rate(self, name: str) -> float:
        """Messages per second of ``name`` over the window."""
        box = self._inputs.get(name, deque())
        self._trim(box, self._now())
        return len(box) / self.window

    def level(self) -> tuple[int, str]:
        """(level, message) of the status now."""
        if self.error:
            return ERROR, self.error
        self._trim(self._recent_rejections, self._now())
        if self._recent_rejections:
            reasons = sorted({r for _, r in self._recent_rejections})
            return WARN, 'rejected input: ' + '; '.join(reasons)
        if self.warning:
            return WARN, self.warning
        return OK, 'running'

    def key_values(self) -> list[tuple[str, str]]:
        """The status's values as (key, text) pairs, in a stable order."""
        median, worst = self.step_times()
        out = [('step time median (ms)', _text(median * 1e3)),
               ('step time worst (ms)', _text(worst * 1e3)),
               ('steps', _text(self.steps))]
        for name in sorted(self._inputs):
            out.append((f'input rate {name} (Hz)', _text(self.input_rate(name))))
            out.append((f'inputs {name}', _text(self.inputs[name])))
        out.append(('rejected', _text(sum(self.rejections.values()))))
        for reason in sorted(self.rejections):
            out.append((f'rejected: {reason}', _text(self.rejections[reason])))
        for key in sorted(self.model):
            out.append((f'model {key}', _text(self.model[key])))
        for key in sorted(self.values):
            out.append((key, _text(self.values[key])))
        return out


class NodeDiagnostics:
    """Publishes ``node``'s status on ``/diagnostics`` every ``period`` s (see module doc)."""

    def __init__(self, node, period: float = 1.0, window: float = 5.0, hardware_id: str = '',
                 update=None):
        """``update()``, when given, runs before each publication (to set values that cost
        something to compute)."""
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType
        from rclpy.qos import QoSProfile
        self.node = node
        self.core = DiagnosticsCore(window)
        self.name = node.get_fully_qualified_name()
        self.hardware_id = hardware_id
        self.update = update
        self._array = DiagnosticArray
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, QoSProfile(depth=10))
        self._timer = node.create_timer(period, self.publish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    # --- what a node reports ------------------------------------------------------------------
    def received(self, name: str):
        """An input message on ``name`` (a short topic name) came in."""
        self.core.add_input(name)

    def rejected(self, reason: str):
        """An input was dropped or refused; ``reason`` says why (a short sentence)."""
        self.core.add_rejection(reason)

    def add_step(self, seconds: float):
        """One step of the node's core took ``seconds``."""
        self.core.add_step(seconds)

    @contextmanager
    def step(self):
        """Times the block as one step."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.core.add_step(time.perf_counter() - t0)

    def set_model(self, **state):
        """Model state, e.g. ``learning=True, source='/path'`` (keys of your choice)."""
        self.core.model.update(state)

    def set_value(self, key: str, value):
        """Any figure of the node (shown as ``key``)."""
        self.core.values[key] = value

    def set_error(self, message: str = ''):
        """ERROR with ``message`` until cleared with ``''``."""
        self.core.error = message

    def set_warning(self, message: str = ''):
        """WARN with ``message`` until cleared with ``''`` (rejections warn by themselves)."""
        self.core.warning = message

    # --- the message --------------------------------------------------------------------------
    def status(self):
        """This node's diagnostic_msgs/DiagnosticStatus now."""
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        level, message = self.core.level()
        return DiagnosticStatus(level=bytes([level]), name=self.name, message=message,
                                hardware_id=self.hardware_id,
                                values=[KeyValue(key=k, value=v)
                                        for k, v in self.core.key_values()])

    def publish(self):
        """Publish the status now (the timer does this every period)."""
        try:
            if self.update is not None:
                self.update()
            msg = self._array(status=[self.status()])
            msg.header.stamp = self.node.get_clock().now().to_msg()
            self._pub.publish(msg)
        except Exception:  # noqa: BLE001 - during shutdown the context may be gone
            pass


def status_values(status) -> dict:
    """A received DiagnosticStatus's values as {key: text} (readers: benchmarks, tests)."""
    return {kv.key: kv.value for kv in status.values}


def level_of(status) -> int:
    """The level of a received DiagnosticStatus as an int (0 OK, 1 WARN, 2 ERROR, 3 STALE)."""
    level = status.level
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)
