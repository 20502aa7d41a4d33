"""arm_htm: the arm HTM node.  Every 20 ms control step it encodes the selected fields, runs
SP + TM (Table I), learns online, predicts one field 1..10 steps ahead and publishes the raw and
filtered predictions; in recall it drives one muscle motor from its own prediction.

Per control step (the bridge stamps the joint states, muscle states and stimulus of one step
alike; the node joins them by stamp): ``ArmHTM.step(fields, learn)`` (see
:mod:`arm_conditioning.model`), then the prediction on ``/arm/prediction`` (ArmPrediction: all
horizons, eq. (1) mean and eq. (2) median) and the node's answer on ``/arm/muscle_command``:
empty (hold: nothing commanded) unless recall is on, then the prediction ``recall_step`` steps
ahead as the POSITION setpoint of ``recall_unit`` (clamped to the motor range).  Every
complete step is answered once, so in lockstep the bridge waits for this node.

Recall (arm paper Sec. IV.B): the prediction becomes the motor setpoint, learning is off while
recall is on, and the setpoint the muscle reports next step (its efference copy) is the
model's next input: the node runs the learned motion from its synapses in closed loop.

Switching: parameters ``learn`` and ``recall`` (and services ``~/set_learning``,
``~/set_recall``), or, reproducibly in lockstep, ``learn_until`` / ``recall_from``: sim times
(s, the observation stamps) from which learning is off / recall is on.  ``~/save_model`` and
``~/load_model`` (SaveModel / LoadModel: a path, or the configured files) save atomically
and load without touching the running model when the file is bad; ``~/reset`` starts a new
sequence (TM and filter histories; learned synapses kept).

Bad input never stops the node (:mod:`sensorimotor_common.inputs`): a message whose stamp is
not a time, is more than ``stamp_tolerance`` from the node's clock (never adopted, so one far
stamp cannot stall the stream) or not after the last step's, or that names more than
:data:`MAX_NAMES` joints or units, is dropped; a step with a missing, malformed or non-finite
field is not learned or predicted; each with a throttled warning naming the field, counted as
rejected on ``/diagnostics``; in recall the last setpoint is held.  ``~/reset`` also forgets
the last step's stamp.  When no
complete step arrives for ``stall_timeout`` wall seconds the node says so (throttled) and, in
recall, repeats the last setpoint.

Sensor QoS (best effort, keep last 5) is overridable at start, e.g.
``-p qos_overrides./arm/joint_states.subscription.reliability:=reliable``.  ``/diagnostics``
(1 Hz): model step time, the three inputs' rates, the steps not run by reason, stalls, the
model state (learning, recall, predicted field, where the model came from).

A managed node (:mod:`sensorimotor_common.lifecycle`): ``configure`` loads the model (a model
that does not load fails the transition, one ERROR line, the node stays unconfigured, no file
written), ``activate`` creates ``/arm/muscle_command`` (the node joins the lockstep loop) and
takes the steps, ``deactivate`` answers with a hold and leaves the loop.  With ``autostart``
(the default) the node does both at start, and a model that does not load is a one-line
refusal to start (exit 1).
"""
from __future__ import annotations

from collections import deque
import math
import sys
import time

from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from sensorimotor_common import topics
from sensorimotor_common.cli import entry_point
from sensorimotor_common.conversions import ns_to_stamp
from sensorimotor_common.model_services import succeeded
from sensorimotor_common.inputs import check_record, Field, guarded, StampGuard, Warnings
from sensorimotor_common.lifecycle import AUTOSTART, current_parameters, ManagedNode
from sensorimotor_common.node_runner import events_executor, print_summary, run_node
from sensorimotor_common.parameters import declare, ParamSpec, register
from sensorimotor_common.statistics import step_times_text

from arm_conditioning.fields import first_bad_field, step_fields
from arm_conditioning.model import CONTROL_PERIOD

NODE_NAME = 'arm_htm'
WARN_PERIOD = 5.0            # s between repeats of a throttled warning
PENDING_STEPS = 64           # stamps waiting for their other messages, at most
STEP_TIMES_KEPT = 10_000     # model step times kept for the summary (a ring)
INPUT_NAMES = ('joint_states', 'muscle_states', 'stimulus')   # /diagnostics input names
REJECTION_TEXT = {           # steps not run, by reason: the /diagnostics sentence
    'incomplete': 'step without all three messages',
    'malformed': 'malformed arm message',
    'bad_field': 'field missing or not finite'}
MAX_NAMES = 64               # joints or units one arm message may name (the arm has 4 and 11)
# the fields of every arm message the node reads before its values (step_fields reads those)
PART_FIELDS = (Field('header.stamp', 'stamp'),)
PART_NAMES = INPUT_NAMES

PARAMETERS = register(NODE_NAME, (
    ParamSpec('model_file', '', 'arm HTM model (.npz) to load at configure; empty = a new '
              'model from fields_file (changeable while unconfigured)', read_only=False),
    ParamSpec('fields_file', '', 'model config (YAML: fields, predicted field, horizons), e.g. '
              'the winner arm_field_search writes; used when model_file is empty (changeable '
              'while unconfigured)', read_only=False),
    ParamSpec('save_file', '', 'file ~/save_model writes when its request names none; empty = '
              'model_file', read_only=False),
    ParamSpec('learn', True, 'learn online (SP, TM, classifier); off while recall is on',
              read_only=False),
    ParamSpec('recall', False, "drive recall_unit's motor from the prediction (closed loop)",
              read_only=False),
    ParamSpec('learn_until', -1.0, 'sim time, s, from which learning is off (reproducible '
              'switch in lockstep); negative = never', -1.0, 1e9, read_only=False),
    ParamSpec('recall_from', -1.0, 'sim time, s, from which recall is on; negative = never',
              -1.0, 1e9, read_only=False),
    ParamSpec('recall_unit', 'biceps_longus', 'muscle unit whose motor recall drives'),
    ParamSpec('recall_step', 1, 'horizon, steps, of the prediction used as the setpoint '
              '(1: the next control step)', 1, 100, read_only=False),
    ParamSpec('recall_filter', 'raw', 'which prediction recall uses: raw or mean3 (eq. 1)',
              choices=('raw', 'mean3'), read_only=False),
    ParamSpec('setpoint_min', -0.10, 'lowest motor position setpoint recall sends, m',
              -1.0, 1.0),
    ParamSpec('setpoint_max', 0.10, 'highest motor position setpoint recall sends, m',
              -1.0, 1.0),
    ParamSpec('stall_timeout', 0.2, 's on the node\'s clock (sim time with use_sim_time) '
              'without a complete step before the node warns and holds the last setpoint',
              0.02, 60.0, read_only=False),
    ParamSpec('warm_up', True, 'compile the kernels on a throw-away model before the first '
              'step (keeps the first steps inside the 20 ms cycle)'),
    AUTOSTART,
), 'arm_htm.yaml')


def load_arm_model(model_file: str, fields_file: str):
    """The ArmHTM the parameters name; ValueError with one line naming the problem."""
    from arm_conditioning.model import ArmHTM, ArmModelConfig
    if model_file:
        try:
            return ArmHTM.load(model_file)
        except FileNotFoundError:
            raise ValueError(f'model file {model_file} does not exist') from None
        except Exception as exc:  # noqa: BLE001 - any failure to load is a refusal
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ValueError(f'cannot load the arm model {model_file}: {text}') from None
    if not fields_file:
        raise ValueError('set model_file (a saved arm model) or fields_file (a model config, '
                         'e.g. the winner of arm_field_search)')
    return ArmHTM(ArmModelConfig.read(fields_file))


def check_recall_horizon(model, k: int):
    """ValueError unless the model predicts ``k`` steps ahead (recall_step)."""
    if k not in model.steps:
        raise ValueError(f'recall_step {k} is not a predicted horizon: the model predicts '
                         f'{list(model.steps)}')


class ArmHTMNode(ManagedNode):
    """Arm sensor streams in; predictions and (in recall) muscle setpoints out; a managed node
    (:mod:`sensorimotor_common.lifecycle`)."""

    UNCONFIGURED_ONLY = ('model_file', 'fields_file')
    SENSOR_TOPICS = (topics.ARM_JOINT_STATES, topics.ARM_MUSCLE_STATES, topics.ARM_STIMULUS)

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.params = p = declare(self, PARAMETERS)
        self.model = None
        self.learn = bool(p['learn'])
        self.recall = bool(p['recall'])
        self.source = ''               # where the model came from (file or config)
        self.steps = 0                 # complete steps the model ran
        self.answered = 0              # complete steps answered on the command topic
        self.rejected = {}             # reason -> count of steps not run
        self.warnings = Warnings(self, WARN_PERIOD)      # warning kind -> count
        self.stamps = StampGuard(self, self.warnings)
        self.step_times = deque(maxlen=STEP_TIMES_KEPT)
        self.last_setpoint = None
        self.last_prediction = None
        self._pending = {}             # stamp ns -> [joint states, muscle states, stimulus]
        self._last_ns = None
        self._last_step_clock = None   # the node's clock (sim time in the sim) at the last step
        self._stalled = False
        self.stalls = 0                # times the stream stalled (no complete step in time)
        self._pred_msg = topics.ARM_PREDICTION.message_class()
        self._cmd_msg = topics.ARM_MUSCLE_COMMAND.message_class()
        self._cmd_pub = None
        self.add_on_set_parameters_callback(self._on_parameters)
        self.diagnostics.update = self._update_diagnostics
        self.start_lifecycle(p['autostart'])

    # --- lifecycle ------------------------------------------------------------------------------
    def _configure(self):
        """Read the parameters, load and check the model (and compile its kernels); make the
        sensor subscriptions, the prediction topic, the services and the stall check."""
        self.params = p = current_parameters(self, PARAMETERS)
        if p['setpoint_min'] >= p['setpoint_max']:
            raise ValueError(f'setpoint_min {p["setpoint_min"]} must be below setpoint_max '
                             f'{p["setpoint_max"]}')
        model = load_arm_model(p['model_file'], p['fields_file'])
        check_recall_horizon(model, p['recall_step'])
        self.model = model
        self.source = p['model_file'] or f'new model of {p["fields_file"]}'
        if p['warm_up']:
            self._warm_up()
        self.learn = bool(p['learn'])
        self.recall = bool(p['recall'])
        self._pending.clear()
        self._last_ns = None
        for i, topic in enumerate(self.SENSOR_TOPICS):
            self.own(self.create_subscription(
                topic.message_class(), topic.name,
                guarded(self.warnings, topic.name, lambda msg, i=i: self._on_part(i, msg)),
                topic.qos_profile(), qos_overriding_options=topic.qos_overriding()))
        self._pred_pub = self.own_lifecycle_publisher(
            self._pred_msg, topics.ARM_PREDICTION.name, topics.ARM_PREDICTION.qos_profile())
        from std_srvs.srv import SetBool, Trigger
        from sensorimotor_interfaces.srv import LoadModel, SaveModel
        self.own(self.create_service(SetBool, '~/set_learning', self._bool_service('learn')))
        self.own(self.create_service(SetBool, '~/set_recall', self._bool_service('recall')))
        self.own(self.create_service(SaveModel, '~/save_model', self._on_save))
        self.own(self.create_service(LoadModel, '~/load_model', self._on_load))
        self.own(self.create_service(Trigger, '~/reset', self._on_reset))
        # on the node's clock: with use_sim_time a lockstep sim that waits is not a stall
        self.own(self.create_timer(0.05, self._check_stall))
        self._set_model_diagnostics()

    def _activate(self) -> str:
        """Answer the steps from now on (the command publisher joins the lockstep loop)."""
        self._cmd_pub = self.own_command_publisher(
            self._cmd_msg, topics.ARM_MUSCLE_COMMAND.name,
            topics.ARM_MUSCLE_COMMAND.qos_profile())
        self._last_step_clock = None
        self._stalled = False
        p = self.params
        return (f'arm_htm ready: {self._describe_model()}; learning '
                f'{"on" if self.learn else "off"}, recall {"on" if self.recall else "off"} '
                f'({p["recall_unit"]}, {p["recall_step"]}-step {p["recall_filter"]} '
                'prediction)')

    def _stop(self):
        """A hold (an empty command: every unit keeps its setpoint, so a recalled motion stops
        where it is), stamped with the newest step seen, so that a lockstep bridge waiting for
        this node's answer is released; then the node leaves the loop."""
        if self._cmd_pub is not None:
            stamps = list(self._pending) + ([self._last_ns] if self._last_ns is not None
                                            else [])
            if stamps:
                msg = self._cmd_msg()
                msg.header.stamp = ns_to_stamp(max(stamps))
                self._cmd_pub.publish(msg)
        self._cmd_pub = None
        self._pending.clear()
        self._stalled = False

    def _release(self):
        self.model = None
        self.source = ''
        self._pending.clear()
        self.diagnostics.set_model(source='', learning=False, recall=False)

    # --- set-up ------------------------------------------------------------------------------
    def _describe_model(self) -> str:
        m = self.model
        return (f'predicts {m.predicted_field} {m.steps[0]}..{m.steps[-1]} steps ahead from '
                f'{", ".join(m.field_names)} ({self.source})')

    def _set_model_diagnostics(self):
        self.diagnostics.set_model(source=self.source, learning=self.learn and not self.recall,
                                   recall=self.recall, predicts=self.model.predicted_field)

    def _warm_up(self):
        """A few steps on a throw-away model of the same config, so numba compiles first."""
        from arm_conditioning.model import ArmHTM
        copy = ArmHTM(self.model.config)
        record = {f.name: 0.5 * (f.minval + f.maxval) for f in self.model.config.fields}
        for learn in (True, True, False):
            copy.step(record, learn=learn)

    def _warn(self, key: str, text: str, rejected: bool = False):
        """A throttled warning per kind (:class:`~sensorimotor_common.inputs.Warnings`);
        ``rejected``: an input dropped, counted on ``/diagnostics`` too."""
        self.warnings.warn(key, text, rejected=key if rejected else None)

    def _update_diagnostics(self):
        d = self.diagnostics
        d.set_value('steps answered', self.answered)
        d.set_value('stalls', self.stalls)
        d.set_value('last setpoint (m)', math.nan if self.last_setpoint is None
                    else self.last_setpoint)

    # --- parameters and services --------------------------------------------------------------
    def _on_parameters(self, params):
        for param in params:
            if param.name in ('learn', 'recall'):
                if param.type_ != Parameter.Type.BOOL:
                    return SetParametersResult(successful=False,
                                               reason=f'{param.name} must be a bool')
            if param.name == 'recall_step' and self.model is not None:
                try:
                    check_recall_horizon(self.model, int(param.value))
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        for param in params:
            if param.name == 'learn':
                self.learn = bool(param.value)
                self.diagnostics.set_model(learning=self.learn)
                self.get_logger().info(f'Learning {"on" if self.learn else "off"}.')
            elif param.name == 'recall':
                self.recall = bool(param.value)
                self.diagnostics.set_model(recall=self.recall)
                self.get_logger().info(f'Recall {"on" if self.recall else "off"}.')
            elif param.name in self.params:
                self.params[param.name] = param.value
        if self.model is not None:
            self._set_model_diagnostics()
        return SetParametersResult(successful=True)

    def _bool_service(self, name: str):
        def handler(request, response):
            result = self.set_parameters([Parameter(name, value=bool(request.data))])[0]
            response.success = bool(result.successful)
            on = bool(self.get_parameter(name).value)
            response.message = f'{"learning" if name == "learn" else name} ' \
                               f'{"on" if on else "off"}'
            return response
        return handler

    def _on_save(self, request, response):
        target = request.path or self.get_parameter('save_file').value or \
            self.params['model_file']
        response.path = ''
        if not target:
            response.success = False
            response.message = 'no file named: give a path, or set save_file or model_file'
            return response
        try:
            self.model.save(target)
        except (OSError, ValueError) as exc:
            response.success = False
            response.message = f'cannot save the model into {target}: {exc}'
            self.get_logger().error(response.message)
            return response
        response.success, response.path = True, str(target)
        response.message = f'saved into {target}'
        self.get_logger().info(f'Model saved into {target}.')
        return response

    def _on_load(self, request, response):
        try:
            model = load_arm_model(request.path, '') if request.path else None
            if model is None:
                raise ValueError('give the path of a saved arm model')
            if self.recall:
                k = self.get_parameter('recall_step').value
                if k not in model.steps:
                    raise ValueError(f'the model does not predict {k} steps ahead '
                                     '(recall_step)')
        except ValueError as exc:
            response.success = False
            response.message = f'model not loaded: {exc}'
            self.get_logger().error(response.message)
            return response
        self.model = model
        self.source = request.path
        self._set_model_diagnostics()
        self._pending.clear()
        return succeeded(self, response, f'loaded {request.path}: {self._describe_model()}',
                         'Model loaded')

    def _on_reset(self, request, response):
        self.model.reset()
        self._pending.clear()
        self._last_ns = None
        self.stamps.reset()
        return succeeded(self, response, 'sequence reset (TM, classifier and filter '
                         'histories; last stamp forgotten)')

    # --- the step -----------------------------------------------------------------------------
    def _on_part(self, index: int, msg):
        """Keep one of a step's three messages; run the step when its three are in.  Ignored
        while the node is not active.  Its stamp and size are checked first (a bad one raises
        BadField: dropped with a warning by :func:`~sensorimotor_common.inputs.guarded`)."""
        if not self.active:
            return
        self.diagnostics.received(INPUT_NAMES[index])
        ns = check_record(msg, PART_FIELDS)['header.stamp']
        for attr in ('name', 'position', 'velocity', 'effort', 'motor_position',
                     'motor_velocity', 'spring_elongation', 'force', 'setpoint', 'control_mode'):
            n = len(getattr(msg, attr, ()))
            if n > MAX_NAMES:
                self._warn('oversized', f'{PART_NAMES[index]}.{attr} has {n} entries, more '
                           f'than {MAX_NAMES}: dropped.', rejected=True)
                return
        if not self.stamps.check(PART_NAMES[index], ns, monotonic=False):
            return
        if self._last_ns is not None and ns <= self._last_ns:
            self.diagnostics.rejected('message not after the last step')
            self._warn('stale', f'Arm message stamped {ns * 1e-9:.3f} s, not after the last '
                       f'step ({self._last_ns * 1e-9:.3f} s): ignored.')
            return
        parts = self._pending.setdefault(ns, [None, None, None])
        parts[index] = msg
        if len(self._pending) > PENDING_STEPS:
            oldest = min(self._pending)
            del self._pending[oldest]
            self._count_rejected('incomplete')
            self._warn('incomplete', f'Step {oldest * 1e-9:.3f} s never got all three arm '
                       'messages (joint states, muscle states, stimulus): dropped.')
        if all(part is not None for part in parts):
            for old in [s for s in self._pending if s < ns]:
                del self._pending[old]
                self._count_rejected('incomplete')
            del self._pending[ns]
            self.take_step(ns, *parts)

    def _count_rejected(self, reason: str):
        """A step not run, by reason (``rejected`` and /diagnostics)."""
        self.rejected[reason] = self.rejected.get(reason, 0) + 1
        self.diagnostics.rejected(REJECTION_TEXT[reason])

    def _switches(self, ns: int):
        """Apply the sim-time switches learn_until / recall_from at this stamp."""
        t = ns * 1e-9
        until, start = self.params['learn_until'], self.params['recall_from']
        if self.learn and until >= 0 and t + 1e-9 >= until:
            self.set_parameters([Parameter('learn', value=False)])
        if not self.recall and start >= 0 and t + 1e-9 >= start:
            self.set_parameters([Parameter('recall', value=True)])

    def take_step(self, ns: int, joint_states, muscle_states, stimulus):
        """One control step on its three messages (stamp ``ns``)."""
        self._last_ns = ns
        self._last_step_clock = self.get_clock().now().nanoseconds
        if self._stalled:
            self._stalled = False
            self.diagnostics.set_warning('')
        self._switches(ns)
        try:
            values = step_fields(joint_states, muscle_states, stimulus)
        except ValueError as exc:
            return self._reject(ns, 'malformed', f'Malformed arm message at {ns * 1e-9:.3f} '
                                f's: {exc}; step not run.')
        bad = first_bad_field(values, self.model.field_names)
        if bad is not None:
            what = 'missing' if bad not in values else f'not finite ({values[bad]})'
            return self._reject(ns, 'bad_field', f'Field {bad} is {what} at {ns * 1e-9:.3f} '
                                's: step not run.')
        learn = self.learn and not self.recall
        t0 = time.perf_counter()
        out = self.model.step(values, learn=learn)
        elapsed = time.perf_counter() - t0
        self.step_times.append(elapsed)
        self.diagnostics.add_step(elapsed)
        self.steps += 1
        self.last_prediction = out
        setpoint = None
        if self.recall:
            setpoint = self._recall_setpoint(out)
        self._answer(ns, setpoint)
        if self._pred_pub.get_subscription_count():
            self._publish_prediction(ns, out, learn)

    def _recall_setpoint(self, out):
        """The setpoint recall sends this step (m), clamped; the last one when there is no
        prediction; None when there has never been one."""
        k = self.params['recall_step']
        i = self.model.steps.index(k)
        value = out.mean3[i] if self.params['recall_filter'] == 'mean3' else out.value[i]
        if not math.isfinite(value):
            self._warn('no_prediction', f'No {k}-step prediction yet: holding the last '
                       'setpoint.')
            return self.last_setpoint
        lo, hi = self.params['setpoint_min'], self.params['setpoint_max']
        if value < lo or value > hi:
            self._warn('clamped', f'Predicted setpoint {value:.4f} m is outside the motor range '
                       f'[{lo:g}, {hi:g}] m: clamped.')
            value = min(max(value, lo), hi)
        self.last_setpoint = float(value)
        return self.last_setpoint

    def _reject(self, ns: int, reason: str, text: str):
        self._count_rejected(reason)
        self._warn(reason, text)
        self._answer(ns, self.last_setpoint if self.recall else None)

    def _answer(self, ns: int, setpoint):
        """The step's answer on the command topic: hold, or recall_unit's setpoint."""
        if self._cmd_pub is None:
            return
        msg = self._cmd_msg()
        msg.header.stamp = ns_to_stamp(ns)
        if setpoint is not None:
            msg.name = [self.params['recall_unit']]
            msg.control_mode = [self._cmd_msg.POSITION]
            msg.setpoint = [float(setpoint)]
        self._cmd_pub.publish(msg)
        self.answered += 1

    def _publish_prediction(self, ns: int, out, learned: bool):
        msg = self._pred_msg()
        msg.header.stamp = ns_to_stamp(ns)
        msg.field = self.model.predicted_field
        msg.period = CONTROL_PERIOD
        msg.steps = [int(k) for k in self.model.steps]
        msg.value = [float(v) for v in out.value]
        msg.mean3 = [float(v) for v in out.mean3]
        msg.median5 = [float(v) for v in out.median5]
        msg.median5_delay_steps = int(self.model.median5_delay_steps)
        msg.anomaly = float(out.anomaly)
        msg.learning = bool(learned)
        msg.recall = bool(self.recall)
        self._pred_pub.publish(msg)

    def _check_stall(self):
        """Say when the sensor stream stalls while the clock runs on; in recall, repeat the
        last setpoint (the motor holds it)."""
        if self._last_step_clock is None or not self.active:
            return
        quiet = (self.get_clock().now().nanoseconds - self._last_step_clock) * 1e-9
        if quiet <= self.get_parameter('stall_timeout').value:
            return
        if not self._stalled:
            self._stalled = True
            self.stalls += 1
            self.diagnostics.set_warning('sensor stream stalled (no complete step within '
                                         'stall_timeout)')
        held = 'holding the last setpoint' if self.recall and self.last_setpoint is not None \
            else 'nothing commanded'
        self._warn('stalled', f'No complete arm step for {quiet:.2f} s (sensor stream '
                   f'stalled): {held}.')
        if self.recall and self.last_setpoint is not None and self._last_ns is not None:
            self._answer(self._last_ns, self.last_setpoint)

    def summary(self) -> str:
        """Steps, rejections and step time, as a log sentence."""
        text = f'{self.steps} steps, {self.answered} answered'
        if self.stalls:
            text += f', {self.stalls} stalls of the sensor stream'
        if self.rejected:
            text += ', not run: ' + ', '.join(f'{k} {v}' for k, v in sorted(self.rejected.items()))
        if self.step_times:
            text += ', ' + step_times_text(self.step_times, 'model step', 0.99)
        return text


@entry_point(NODE_NAME, ros=True)
def main(args=None):
    """Entry point: ``arm_htm --ros-args -p fields_file:=FIELDS.yaml [-p recall:=true]``."""
    return run_node(ArmHTMNode, NODE_NAME, args=args, until=lambda node: node.done,
                    on_exit=print_summary('arm_htm'), executor=events_executor)


if __name__ == '__main__':
    sys.exit(main())
