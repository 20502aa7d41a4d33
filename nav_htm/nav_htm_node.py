"""nav_htm: the Nav-HTM node of Zhang et al. 2018, predicting the next motion command one step
ahead.

Design: the encoder node (``nav_htm_encoder``) publishes each sample twice, the eq. (13) SDR on
``/nav_htm/sdr`` and its decoded record on ``/nav_htm/record``; this node reads the record
(sensorimotor_interfaces/NavRecord: stamp, category, ROI minimum depth, motion, flags).  The
record carries what the SDR cannot (the exact minimum depth, the motion), and in closed loop the
motion part of the input is replaced by this node's own previous command, which needs the
fields, not the bits: :meth:`nav_htm.model.NavHTM.step` encodes them again with the same
:class:`~nav_htm.encoding.NavEncoder`, so the model sees the SDR the encoder published (open
loop) or that SDR with the fed-back motion bits (closed loop).  In ``nav_htm_composed``
(:mod:`nav_htm.nav_htm_composed`) both nodes share one process and the encoder hands each
record to :meth:`NavHTMNode.take_record` directly; this node then has no record subscription.

Per record: ``model.step(category, min_depth, v, w, bearing, learn)`` (the landmark bearing
from the record's SDR, :meth:`nav_htm.encoding.NavEncoder.decode_bearing`; SP + TM + predictor
+ anomaly likelihood with the action retrieval above P_th = 0.90, the Nav-HTM paper's "Anomaly
detection"), then the predicted command on ``/nav_htm/predicted_cmd`` (TwistStamped, m/s and
rad/s, stamped with the observation), the likelihood on ``/nav_htm/anomaly_likelihood``
(NavAnomaly) and, when the prediction was replaced by the remembered action, an event on
``/nav_htm/retrieval`` (NavRetrieval); :func:`anomaly_from_message` gives the former back as a
dict.

Closed loop (``closed_loop:=true``, the paper's online experiment): the motion of the first
sample comes from the sensors; from then on the node's own predicted command is fed back as
the motion input, and it is published on ``/cmd_vel`` (which releases the lockstep bridge).
``impulse_step``/``impulse_amplitude`` add the paper's impulse (cm/s on the translational speed)
to that prediction: it is driven and fed back, and the next step's likelihood sees it.

Services: ``~/set_learning`` (std_srvs/SetBool, same as the ``learn`` parameter),
``~/save_model`` (std_srvs/Trigger: :meth:`NavHTM.save` into ``save_dir`` or ``model_dir``,
new files first and the manifest replaced last, so a crash leaves a loadable model),
``~/reset`` (std_srvs/Trigger: sequence reset; in closed loop the next motion comes from the
sensors again; the last record stamp is forgotten).  The model folder is never written except
through ``~/save_model``.

A managed node (:mod:`sensorimotor_common.lifecycle`): ``configure`` loads the model (a model
that does not load fails the transition, one ERROR line, the node stays unconfigured),
``activate`` starts the predictions (and in closed loop ``/cmd_vel``), ``deactivate`` sends a
zero Twist and ignores records until the next ``activate``.  With ``autostart`` (the default)
the node does both at start, and a model that does not load is a one-line refusal to start
(exit 1).

Bad records never stop the node (:mod:`sensorimotor_common.inputs`): every field is checked
(:func:`~nav_htm.nav_htm_encoder_node.message_fields`) and a bad record is dropped with a throttled
warning naming the field; a record stamped not after the last one, or more than
``stamp_tolerance`` from the node's clock, is dropped (a far one is never adopted).  The
step and stage times keep the last :data:`~nav_htm.nav_htm_encoder_node.STAGE_LOG_ROWS` steps.
"""
from __future__ import annotations

from collections import deque
import dataclasses
import math
from pathlib import Path
import sys
import time

from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter

from nav_htm.nav_htm_encoder_node import (decode_record, message_fields, STAGE_LOG_ROWS,
                                          write_stage_log)
from sensorimotor_common import topics
from sensorimotor_common.cli import entry_point
from sensorimotor_common.conversions import ns_to_stamp, stamp_to_ns
from sensorimotor_common.inputs import guarded, StampGuard, Warnings
from sensorimotor_common.lifecycle import AUTOSTART, current_parameters, ManagedNode
from sensorimotor_common.model_services import model_services, succeeded
from sensorimotor_common.node_runner import events_executor, run_node
from sensorimotor_common.parameters import declare, ParamSpec, register

NODE_NAME = 'nav_htm'
WARN_PERIOD = 5.0

PARAMETERS = register(NODE_NAME, (
    ParamSpec('model_dir', '', 'folder of the trained model written by nav_htm_train; '
              'required (read at configure; changeable while unconfigured)', read_only=False),
    ParamSpec('save_dir', '', 'folder ~/save_model writes to; empty = model_dir',
              read_only=False),
    ParamSpec('closed_loop', False, 'drive /cmd_vel with the predictions and feed them back '
              'as the motion input (the Nav-HTM paper\'s online experiment)'),
    ParamSpec('learn', False, 'learn online from the input stream (SP and TM)',
              read_only=False),
    ParamSpec('p_threshold', 0.90, 'anomaly likelihood above which the fed-back action is '
              'replaced by the remembered one (Zhang et al. 2018: P_th = 0.90)', 0.001, 0.999),
    ParamSpec('impulse_step', 0, 'add the impulse to this prediction (1-based; Zhang et al. '
              '2018: 65); 0 = none', 0, 10**9),
    ParamSpec('impulse_amplitude', 15.0, 'impulse on the predicted translational speed, cm/s '
              '(Zhang et al. 2018: 15)', -100.0, 100.0),
    ParamSpec('warm_up', True, 'compile the kernels on a throw-away copy of the model before '
              'the first sample (keeps the first lockstep step fast)'),
    ParamSpec('stage_log', '', 'file the per-step stage times are written to when the node '
              'stops (JSON lines, see STAGES; nav_htm_benchmark reads it); empty = none'),
    AUTOSTART,
), 'nav_htm.yaml')

STAGES = ('stamp_ns', 't_record', 't_stepped', 't_commanded', 't_published')
"""Fields of a stage-time row: the record's stamp, then ``time.perf_counter()`` (the system's
monotonic clock) at the record's callback, after the model step, after the command was
published (``/cmd_vel`` in closed loop, else the prediction) and after every message was."""


def load_model(model_dir: str):
    """The NavHTM of a model folder; ValueError with one line naming the problem."""
    if not model_dir:
        raise ValueError('parameter model_dir is not set (the folder written by nav_htm_train)')
    if not Path(model_dir).is_dir():
        raise ValueError(f'model folder {model_dir} does not exist')
    from nav_htm.model import NavHTM
    try:
        return NavHTM.load(model_dir)
    except Exception as exc:  # noqa: BLE001 - any failure to load is a refusal to start
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f'cannot load the Nav-HTM model in {model_dir}: {text}') from None


def set_threshold(model, p_threshold: float):
    """Set P_th (``NavHTMConfig.likelihood_threshold``) on a NavHTM."""
    model.config = dataclasses.replace(model.config, likelihood_threshold=float(p_threshold))


class NavHTMNode(ManagedNode):
    """Records in, predicted commands (and in closed loop /cmd_vel) out; a managed node
    (:mod:`sensorimotor_common.lifecycle`): configure loads the model, activate starts the
    predictions and the commands, deactivate stops the robot."""

    UNCONFIGURED_ONLY = ('model_dir',)

    def __init__(self, record_topic: bool = True, **kwargs):
        """``record_topic=False`` (the composed process, :mod:`nav_htm.nav_htm_composed`): no
        ``/nav_htm/record`` subscription; the records come in through :meth:`take_record`."""
        super().__init__(NODE_NAME, **kwargs)
        self.params = p = declare(self, PARAMETERS)
        self.model = None
        self.learn = bool(p['learn'])
        self.steps = 0
        self.retrievals = 0
        self.max_likelihood = 0.0
        self.step_times = deque(maxlen=STAGE_LOG_ROWS)    # wall s of each model step
        self.stage_times = deque(maxlen=STAGE_LOG_ROWS)   # per step: STAGES
        self.warnings = Warnings(self)
        self.stamps = StampGuard(self, self.warnings)
        self.message_fields = None     # the record's field checks (set by configure)
        self.last_prediction = None
        self._feedback = None         # closed loop: (v, w) fed back as the next motion input
        self._record_topic = bool(record_topic)
        self._record_sub = None
        self._cmd_pub = None
        self.records_matched = False
        self._msg_types = {'pred': topics.PREDICTED_CMD.message_class(),
                           'likelihood': topics.ANOMALY_LIKELIHOOD.message_class(),
                           'retrieval': topics.RETRIEVAL_EVENT.message_class()}
        self._cmd_msg = topics.CMD_VEL.message_class()()
        self.add_on_set_parameters_callback(self._on_parameters)
        self.start_lifecycle(p['autostart'])

    # --- lifecycle ------------------------------------------------------------------------------
    def _configure(self):
        """Load and check the model (and compile its kernels); make the topics and services."""
        self.params = p = current_parameters(self, PARAMETERS)
        model = load_model(p['model_dir'])
        set_threshold(model, p['p_threshold'])
        if p['warm_up']:
            self._warm_up(p['model_dir'])
        self.model = model
        encoding = model.config.encoding
        self.message_fields = message_fields(len(encoding.categories), encoding.total_bits)
        self.stamps.reset()
        self.learn = bool(p['learn'])
        self._feedback = None
        self._pred_pub = self.own_lifecycle_publisher(
            self._msg_types['pred'], topics.PREDICTED_CMD.name,
            topics.PREDICTED_CMD.qos_profile())
        self._lik_pub = self.own_lifecycle_publisher(
            self._msg_types['likelihood'], topics.ANOMALY_LIKELIHOOD.name,
            topics.ANOMALY_LIKELIHOOD.qos_profile())
        self._ret_pub = self.own_lifecycle_publisher(
            self._msg_types['retrieval'], topics.RETRIEVAL_EVENT.name,
            topics.RETRIEVAL_EVENT.qos_profile())
        if self._record_topic:
            self._record_sub = self.own(self.create_subscription(
                topics.NAV_RECORD.message_class(), topics.NAV_RECORD.name,
                guarded(self.warnings, topics.NAV_RECORD.name, self._on_record),
                topics.NAV_RECORD.qos_profile()))
            # steady clock: with use_sim_time there is no /clock before the bridge starts
            self._match_timer = self.own(self.create_timer(
                0.05, self._check_matched, clock=Clock(clock_type=ClockType.STEADY_TIME)))
        for service in model_services(self, 'learn', lambda path: self.model.save(path),
                                      p['model_dir'], self._on_reset):
            self.own(service)
        self.diagnostics.set_model(source=p['model_dir'], learning=self.learn,
                                   closed_loop=bool(p['closed_loop']))

    def _activate(self) -> str:
        p = self.params
        if p['closed_loop']:
            self._cmd_pub = self.own_command_publisher(
                topics.CMD_VEL.message_class(), topics.CMD_VEL.name, topics.CMD_VEL.qos_profile())
        return (f'nav_htm ready: model {p["model_dir"]}, '
                f'{"closed" if p["closed_loop"] else "open"} loop, learning '
                f'{"on" if self.learn else "off"}, P_th {p["p_threshold"]:g}')

    def _stop(self):
        """Closed loop: a zero Twist on /cmd_vel; the next motion input comes from the sensors
        again (the fed-back prediction is no longer what drives the robot)."""
        if self._cmd_pub is not None:
            self._cmd_msg.linear.x = self._cmd_msg.angular.z = 0.0
            self._cmd_pub.publish(self._cmd_msg)
        self._cmd_pub = None
        self._feedback = None

    def _release(self):
        self.model = None
        self._record_sub = None
        self.records_matched = False
        self.diagnostics.set_model(source='')

    def _check_matched(self):
        """Say once when the record stream has a matched publisher (graphs wait for it)."""
        if self._record_sub.get_publisher_count() > 0:
            self.records_matched = True
            self.get_logger().info('Record stream matched.')
            self._match_timer.cancel()

    def _warm_up(self, model_dir: str):
        """One step of each kind on a second copy, so numba compiles before the first sample."""
        copy = load_model(model_dir)
        set_threshold(copy, self.params['p_threshold'])
        for learn in (False, True):
            copy.step(0, 2.0, 0.0, 0.0, learn=learn)
        copy.reset()

    def _warn(self, key: str, text: str):
        self.warnings.warn(key, text, rejected=key)

    # --- parameters and services --------------------------------------------------------------
    def _on_parameters(self, params):
        for param in params:
            if param.name == 'learn':
                if param.type_ != Parameter.Type.BOOL:
                    return SetParametersResult(successful=False, reason='learn must be a bool')
                self.learn = bool(param.value)
                self.diagnostics.set_model(learning=self.learn)
                self.get_logger().info(f'Learning {"on" if self.learn else "off"}.')
        return SetParametersResult(successful=True)

    def _on_reset(self, request, response):
        self.model.reset()
        self._feedback = None
        self.stamps.reset()
        return succeeded(self, response, 'sequence reset')

    # --- the step -----------------------------------------------------------------------------
    def _on_record(self, msg):
        """A ``/nav_htm/record`` message: decoded and every field checked (a bad one raises
        a BadField, which :func:`~sensorimotor_common.inputs.guarded` turns into a throttled
        warning), then one step."""
        t_record = time.perf_counter()
        if not self.active:
            return                     # inactive: inputs are ignored
        self.diagnostics.received('record')
        self.take_record(decode_record(msg, fields=self.message_fields), t_record)

    def take_record(self, rec: dict, t_record: float):
        """One step on a checked record (:func:`~nav_htm.nav_htm_encoder_node.decode_record` of a
        ``/nav_htm/record`` message, or the encoder's dict handed over in the composed
        process); ``t_record``: ``time.perf_counter()`` when it came in (stage log).  Ignored
        while the node is not active."""
        if not self.active:
            return
        ns = int(rec['stamp_ns'])
        if not self.stamps.check('record', ns):
            return
        if self._feedback is not None:
            v_in, w_in = self._feedback
        else:
            v_in, w_in = float(rec['v_mps']), float(rec['w_radps'])
        t0 = time.perf_counter()
        try:
            # the landmark bearing: handed over in-process, or the state the SDR's bearing
            # field carries (a NavRecord has no field of its own for it)
            bearing = rec.get('bearing_deg')
            if bearing is None and 'bits' in rec:
                bearing = self.model.encoder.decode_bearing(rec['bits'])
            pred = self.model.step(int(rec['category']), rec['min_depth_m'], v_in, w_in,
                                   bearing, learn=self.learn)
        except ValueError as exc:
            self._warn('step', f'Nav-HTM rejected the sample at {ns * 1e-9:.3f} s: {exc}')
            return
        t_stepped = time.perf_counter()
        self.step_times.append(t_stepped - t0)
        self.diagnostics.add_step(t_stepped - t0)
        self.steps += 1
        self.last_prediction = pred
        v, w = float(pred.v_mps), float(pred.w_radps)
        if not (math.isfinite(v) and math.isfinite(w)):
            self._warn('prediction', 'Nav-HTM predicted no command (NaN): sending stop.')
            v, w = 0.0, 0.0
        impulse = self.steps == self.params['impulse_step']
        if impulse:
            v += self.params['impulse_amplitude'] / 100.0
            self.get_logger().info(f'Impulse of {self.params["impulse_amplitude"]:g} cm/s on '
                                   f'prediction {self.steps}.')
        # the command first (it is what the robot waits for; closed loop: one Twist message
        # kept and refilled, so nothing is built before it goes out), the diagnostics after
        if self._cmd_pub is not None:
            self._feedback = (v, w)
            cmd = self._cmd_msg
            cmd.linear.x, cmd.angular.z = v, w
            self._cmd_pub.publish(cmd)
        # a topic without a matched subscriber gets no message built (nothing would be sent)
        out = None
        if self._pred_pub.get_subscription_count():
            out = self._msg_types['pred']()
            out.header.stamp = ns_to_stamp(ns)
            out.header.frame_id = 'base_footprint'
            out.twist.linear.x, out.twist.angular.z = v, w
            if self._cmd_pub is None:
                self._pred_pub.publish(out)
        t_commanded = time.perf_counter()
        likelihood = float(pred.likelihood)
        self.max_likelihood = max(self.max_likelihood, likelihood) if math.isfinite(
            likelihood) else self.max_likelihood
        if pred.retrieved:
            self.retrievals += 1
        if self._lik_pub.get_subscription_count():
            m = self._msg_types['likelihood'](
                step=self.steps, raw_anomaly=float(pred.raw_anomaly), likelihood=likelihood,
                log_likelihood=float(pred.log_likelihood), retrieved=bool(pred.retrieved),
                impulse=bool(impulse), category=int(rec['category']),
                min_depth=float(rec['min_depth_m']), sent_linear=v_in, sent_angular=w_in,
                input_linear=float(getattr(pred, 'input_v_mps', v_in)),
                input_angular=float(getattr(pred, 'input_w_radps', w_in)), linear=v,
                angular=w)
            m.header.stamp, m.header.frame_id = ns_to_stamp(ns), 'base_footprint'
            self._lik_pub.publish(m)
        if pred.retrieved and self._ret_pub.get_subscription_count():
            m = self._msg_types['retrieval'](
                step=self.steps, likelihood=likelihood,
                p_threshold=float(self.params['p_threshold']), linear=v, angular=w,
                retrieved_from=-1 if pred.retrieved_from is None else int(pred.retrieved_from))
            m.header.stamp, m.header.frame_id = ns_to_stamp(ns), 'base_footprint'
            self._ret_pub.publish(m)
        if self._cmd_pub is not None and out is not None:
            self._pred_pub.publish(out)
        self.stage_times.append((ns, t_record, t_stepped, t_commanded, time.perf_counter()))

    def summary(self) -> str:
        """Steps, retrievals, likelihood and step time, as a log sentence."""
        text = (f'{self.steps} steps, {self.retrievals} retrievals, max likelihood '
                f'{self.max_likelihood:.3f}')
        if self.step_times:
            st = sorted(self.step_times)
            text += (f', model step median {st[len(st) // 2] * 1e3:.2f} ms, p90 '
                     f'{st[min(len(st) - 1, int(0.9 * len(st)))] * 1e3:.2f} ms')
        return text


def _num(x):
    """A float, None for NaN/inf (the dicts below keep the JSON-era meaning of None)."""
    x = float(x)
    return x if math.isfinite(x) else None


def anomaly_from_message(msg) -> dict:
    """sensorimotor_interfaces/NavAnomaly -> dict: ``stamp_ns``, ``step``, ``raw``,
    ``likelihood``, ``log_likelihood`` (None for NaN), ``retrieved``, ``impulse``,
    ``category``, ``min_depth_m``, ``sent_v_mps``, ``sent_w_radps``, ``input_v_mps``,
    ``input_w_radps``, ``v_mps``, ``w_radps``."""
    return {'stamp_ns': stamp_to_ns(msg.header.stamp), 'step': int(msg.step),
            'raw': _num(msg.raw_anomaly), 'likelihood': _num(msg.likelihood),
            'log_likelihood': _num(msg.log_likelihood), 'retrieved': bool(msg.retrieved),
            'impulse': bool(msg.impulse), 'category': int(msg.category),
            'min_depth_m': _num(msg.min_depth), 'sent_v_mps': msg.sent_linear,
            'sent_w_radps': msg.sent_angular, 'input_v_mps': msg.input_linear,
            'input_w_radps': msg.input_angular, 'v_mps': msg.linear, 'w_radps': msg.angular}


def retrieval_from_message(msg) -> dict:
    """sensorimotor_interfaces/NavRetrieval -> dict: ``stamp_ns``, ``step``, ``likelihood``,
    ``p_threshold``, ``v_mps``, ``w_radps``, ``retrieved_from`` (None when unknown)."""
    return {'stamp_ns': stamp_to_ns(msg.header.stamp), 'step': int(msg.step),
            'likelihood': _num(msg.likelihood), 'p_threshold': msg.p_threshold,
            'v_mps': msg.linear, 'w_radps': msg.angular,
            'retrieved_from': None if msg.retrieved_from < 0 else int(msg.retrieved_from)}


@entry_point(NODE_NAME, ros=True)
def main(args=None):
    """Entry point: ``nav_htm --ros-args -p model_dir:=MODEL -p closed_loop:=true``."""
    def on_exit(node):
        print(f'nav_htm stopped: {node.summary()}.', file=sys.stderr, flush=True)
        write_stage_log(node.params['stage_log'], STAGES, node.stage_times)

    return run_node(NavHTMNode, NODE_NAME, args=args, until=lambda node: node.done,
                    on_exit=on_exit, executor=events_executor)


if __name__ == '__main__':
    sys.exit(main())
