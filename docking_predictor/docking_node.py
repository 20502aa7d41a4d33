"""docking: the NAO docking behaviour of Zhong et al. 2013 as a node (camera in, walk command out).

Per head-camera frame (``/nao/camera/image_raw``, rgb8, stamped with its capture time) one
:meth:`~docking_predictor.agent.DockingAgent.step`: landmark identities (section 3.1), population
code (eq. 2-3), Elman prediction (eq. 4-6), CACLA actor (eq. 7-8).  Mode (section 4.2.2):

``predictive``
    direction and torso units read the average of the predicted and the observed identities,
    the grasp unit the prediction alone;
``reactive``
    every unit reads the observation.

Out, for every frame exactly once (so a lockstep bridge advances one step per frame): a grasp
Bool on ``/nao/grasp`` (only when the grasp unit fires, published before the Twist, which is
then a halting step; with ``hold_grasp`` every later frame of the trial gets the grasp again,
since the grasp ends the approach) and the walk command on ``/cmd_vel`` as a Twist in the
docking mapping (``linear.x, linear.y = speed * 0.1 m/s * (cos, sin)(direction)``,
``angular.z = turn / 0.3 s``).
Then the estimate for plotting on ``/docking/estimate`` (sensorimotor_interfaces/DockingEstimate:
stamped with the frame's capture time, ``percept`` and ``predicted`` identities (I1 px, I2, I3 px;
NaN when none), the command, ``stop_reason`` (its STOP_* constant), ``step_time`` = wall s of
the step inside the node; :func:`estimate_from_message` gives it back as a dict).

Bad input never crashes the node and never lets the robot walk blind: a frame of the wrong
size or encoding, a frame stamped more than ``stamp_tolerance`` from the node's clock, a
frame without the landmark, NaN anywhere in the decision, or an error in the core gives a
throttled warning and the STOP command (zero Twist); a docking state or world info with a
bad field is dropped with a throttled warning naming it (:mod:`sensorimotor_common.inputs`).

Learning (``learning`` parameter, or ``~/set_learning``): the agent explores (CACLA's Gaussian)
and learns (eq. 10-13) from the reward of each step, read from the simulator's
``/sim/docking/state`` (1 when a grasp took effect in the stopping area with the goblet in
reach, 0 on a missed grasp or a collision, both terminal; 0 otherwise).  That topic is
the environment's reward channel only: it is subscribed while learning and never steers.  A
frame waits (at most ``reward_timeout`` s) for the state of its step, so that the reward of the
previous decision is given before the next one.

Services: ``~/reset`` (std_srvs/Trigger: trial start, Elman context cleared), ``~/save_model``
(Trigger: :meth:`DockingAgent.save` into ``save_dir`` or ``model_dir``, atomically),
``~/set_learning`` (SetBool).  A frame stamped before the previous one (sim time went back,
e.g. a restarted bridge) also starts a new trial.  The bridge's ``/sim/reset`` keeps its clock
running, and frames of the old trial may still arrive after ``~/reset``: with
``await_trial_start`` those are answered with STOP, without the agent, until the first frame
stamped at or after the trial start the bridge announces next (``/sim/world_info``,
its stamp), which starts the trial.  The model folder is written only by ``~/save_model``.

A managed node (:mod:`sensorimotor_common.lifecycle`): ``configure`` loads the model (a model
that does not load fails the transition, one ERROR line, the node stays unconfigured),
``activate`` creates ``/nao/grasp`` and ``/cmd_vel`` and answers frames, ``deactivate`` sends
the STOP command and answers nothing until the next ``activate``.  With ``autostart`` (the
default) the node does both at start, and a model that does not load is a one-line refusal to
start (exit 1).
"""
from __future__ import annotations

from collections import deque
import math
from pathlib import Path
import time

from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter

from sensorimotor_common import topics
from sensorimotor_common.cli import entry_point
from sensorimotor_common.conversions import image_to_array, ns_to_stamp, stamp_to_ns
from sensorimotor_common.inputs import check_record, Field, guarded, StampGuard, Warnings
from sensorimotor_common.lifecycle import AUTOSTART, current_parameters, ManagedNode
from sensorimotor_common.model_services import model_services
from sensorimotor_common.node_runner import print_summary, run_node
from sensorimotor_common.parameters import declare, ParamSpec, register
from sensorimotor_common.statistics import step_times_text

NODE_NAME = 'docking'
MODES = ('predictive', 'reactive')
WARN_PERIOD = 5.0               # s between repeats of a throttled warning
AWAIT_TIMEOUT = 0.5             # wall s a frame after ~/reset waits for the trial start
# walk mapping of the docking world (sim_bridge/docking_io.py): one 30 mm step per 0.3 s
STEP_LENGTH = 0.030             # m, a full step (speed 1)
STEP_PERIOD = 0.3               # s per step
FULL_SPEED = STEP_LENGTH / STEP_PERIOD   # m/s of speed 1

STEP_TIMES_KEPT = 100_000      # step times kept (the last ones): bounded for any run
# the fields of a /sim/docking/state the node reads (learning: the reward of a step)
STATE_FLAGS = ('collision', 'grasp_executed', 'in_stopping_area', 'grasp_reached')
STATE_FIELDS = (Field('has_image', 'bool'), Field('image_stamp', 'stamp')) + tuple(
    Field(name, 'bool') for name in STATE_FLAGS)
# the fields of the bridge's /sim/world_info the node reads (await_trial_start): the resets
# so far and the current trial's start (the header stamp)
WORLD_INFO_FIELDS = (Field('resets', 'int', 0), Field('header.stamp', 'stamp'))

PARAMETERS = register(NODE_NAME, (
    ParamSpec('model_dir', '', 'folder of the DockingAgent model (agent.json + weights, '
              'written by the docking training); required (read at configure; changeable '
              'while unconfigured)', read_only=False),
    ParamSpec('save_dir', '', 'folder ~/save_model writes to; empty = model_dir',
              read_only=False),
    ParamSpec('mode', 'predictive', 'predictive: motor units on the mean of prediction and '
              'observation, grasp on the prediction (section 4.2.2); reactive: observation only',
              choices=MODES),
    ParamSpec('learning', False, 'trial learning: explore and update CACLA from the reward on '
              '/sim/docking/state', read_only=False),
    ParamSpec('hold_grasp', True, 'once the grasp unit fired, answer every later frame of '
              'the trial with the grasp (it ends the approach) until the next trial'),
    ParamSpec('seed', 0, 'seed of the exploration noise', 0, 2**31 - 1),
    ParamSpec('image_width', 320, 'expected camera width, px (QVGA)', 16, 640),
    ParamSpec('image_height', 240, 'expected camera height, px (QVGA)', 16, 480),
    ParamSpec('reward_timeout', 1.0, 'learning: wall s a frame waits for the state of its step '
              'before it is answered without a reward', 0.0, 60.0, read_only=False),
    ParamSpec('warm_up', True, 'compile the kernels on a throw-away copy of the model before '
              'the first frame (keeps the first lockstep step fast)'),
    ParamSpec('await_trial_start', False, 'after ~/reset, answer every frame with STOP (the '
              'agent untouched) until one stamped at or after the trial start that the bridge '
              'announces next on /sim/world_info (docking_trials_dds: frames of the old trial '
              'still arrive, and sim time runs on across /sim/reset)'),
    AUTOSTART,
), 'docking.yaml')


def load_agent(model_dir: str, seed: int = 0):
    """The DockingAgent of a model folder; ValueError with one line naming the problem."""
    if not model_dir:
        raise ValueError('parameter model_dir is not set (the folder of a trained docking '
                         'model)')
    if not Path(model_dir).is_dir():
        raise ValueError(f'model folder {model_dir} does not exist')
    from docking_predictor.agent import DockingAgent
    try:
        return DockingAgent.load(model_dir, seed=seed)
    except Exception as exc:  # noqa: BLE001 - any failure to load is a refusal to start
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f'cannot load the docking model in {model_dir}: {text}') from None


def decision_velocity(direction: float, speed: float, turn: float) -> tuple[float, float, float]:
    """Walk command -> (vx m/s, vy m/s, wz rad/s) of the docking Twist mapping."""
    v = speed * FULL_SPEED
    return v * math.cos(direction), v * math.sin(direction), turn / STEP_PERIOD


def reward_from_state(state: dict) -> tuple[float, bool]:
    """(reward, terminal) of one docking step from its ground-truth state (Zhong et al. 2013, eq.
    12).

    Terminal when a grasp took effect or the robot collided, with the reward of
    :func:`docking_predictor.training.trial_rewards` for the outcome (1 docked: the grasp in
    the stopping area with the goblet in reach; 0 a missed grasp or a collision); 0 and not
    terminal otherwise (the in-process trial learning's rewards).
    """
    from docking_predictor.training import trial_rewards
    if state.get('collision'):
        return trial_rewards('collision'), True
    if state.get('grasp_executed'):
        ok = bool(state.get('in_stopping_area')) and bool(state.get('grasp_reached'))
        return trial_rewards('docked' if ok else 'grasp_missed'), True
    return 0.0, False


def _clean(values) -> list | None:
    """(3,) identities -> JSON list, None entries for NaN; None when all are NaN."""
    if values is None:
        return None
    out = [float(v) if math.isfinite(float(v)) else None for v in values]
    return None if all(v is None for v in out) else out


STOP_REASONS = ('', 'not_seen', 'nan', 'grasp', 'no_prediction', 'bad_frame', 'error',
                'awaiting_trial')
"""Stop reasons by DockingEstimate STOP_* number ('' = STOP_NONE, walking)."""


def estimate_from_message(msg) -> dict:
    """sensorimotor_interfaces/DockingEstimate -> dict: ``stamp_ns`` (capture), ``trial``,
    ``mode``, ``learning``, ``seen``, ``percept`` and ``predicted`` ([I1, I2, I3], None
    entries for NaN; None when all are NaN), ``command`` {direction, speed, turn, grasp},
    ``stop_reason`` (a name of :data:`STOP_REASONS`), ``grasp_held``, ``step_ms``, and
    ``grasp_prob`` when evaluated."""
    c = msg.command
    out = {'stamp_ns': stamp_to_ns(msg.header.stamp), 'trial': int(msg.trial),
           'mode': msg.mode, 'learning': bool(msg.learning), 'seen': bool(msg.seen),
           'percept': _clean((msg.percept.i1, msg.percept.i2, msg.percept.i3)),
           'predicted': _clean((msg.predicted.i1, msg.predicted.i2, msg.predicted.i3)),
           'command': {'direction': c.direction, 'speed': c.speed, 'turn': c.turn,
                       'grasp': bool(c.grasp)},
           'stop_reason': STOP_REASONS[msg.stop_reason] if msg.stop_reason < len(
               STOP_REASONS) else 'unknown',
           'grasp_held': bool(msg.grasp_held), 'step_ms': msg.step_time * 1e3}
    if math.isfinite(msg.grasp_probability):
        out['grasp_prob'] = msg.grasp_probability
    return out


class DockingNode(ManagedNode):
    """Head-camera frames in; walk command, grasp and estimate out (see the module docstring);
    a managed node (:mod:`sensorimotor_common.lifecycle`)."""

    UNCONFIGURED_ONLY = ('model_dir',)

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.params = p = declare(self, PARAMETERS)
        self.agent = None
        self.predictive = p['mode'] == 'predictive'
        self.learning = bool(p['learning'])
        self.frames = 0               # frames answered
        self.stops = {}               # stop_reason -> count
        self.warnings = Warnings(self, WARN_PERIOD)     # warning kind -> count
        self.stamps = StampGuard(self, self.warnings)
        self.step_times = deque(maxlen=STEP_TIMES_KEPT)  # wall s inside the node per frame
        self.trials = 1
        self._reset_trial_state()
        self._states = deque(maxlen=32)
        self._state_sub = None
        self._grasp_pub = self._cmd_pub = None
        self._twist = topics.CMD_VEL.message_class()
        self._bool = topics.GRASP.message_class()
        self._estimate = topics.DOCKING_ESTIMATE.message_class()   # message classes
        self.add_on_set_parameters_callback(self._on_parameters)
        self.start_lifecycle(p['autostart'])

    def _reset_trial_state(self):
        self._last_stamp = None
        self._frame_id = ''           # frame id of the last answered image (the estimates')
        self._episode_over = False    # learning: terminal reward given, until the next trial
        self._grasp_held = False      # hold_grasp: the grasp fired in this trial
        self._held = None             # learning: (msg, wall time) waiting for its state
        self._bridge_resets = None    # await_trial_start: resets the world info reported
        self._awaiting = None         # await_trial_start: resets count at ~/reset, or None
        self._trial_start_ns = None   # await_trial_start: the announced start being awaited
        self._await_held = None       # await_trial_start: (msg, wall time) until it is known

    # --- lifecycle ------------------------------------------------------------------------------
    def _configure(self):
        """Load and check the agent (and compile its kernels); make the topics and services."""
        self.params = p = current_parameters(self, PARAMETERS)
        agent = load_agent(p['model_dir'], seed=p['seed'])
        self.predictive = p['mode'] == 'predictive'
        if self.predictive and agent.elman is None:
            raise ValueError(f'the model in {p["model_dir"]} has no Elman network: it cannot '
                             'run in predictive mode (use mode:=reactive)')
        if p['warm_up']:
            self._warm_up(p['model_dir'])
        self.agent = agent
        self.learning = bool(p['learning'])
        self._reset_trial_state()
        self._est_pub = self.own_lifecycle_publisher(
            self._estimate, topics.DOCKING_ESTIMATE.name, topics.DOCKING_ESTIMATE.qos_profile())
        self.own(self.create_subscription(
            topics.HEAD_IMAGE.message_class(), topics.HEAD_IMAGE.name,
            guarded(self.warnings, topics.HEAD_IMAGE.name, self._on_image),
            topics.HEAD_IMAGE.qos_profile(),
            qos_overriding_options=topics.HEAD_IMAGE.qos_overriding()))
        self._set_state_subscription(self.learning)
        if p['await_trial_start']:
            t = topics.WORLD_INFO
            self.own(self.create_subscription(
                t.message_class(), t.name, guarded(self.warnings, t.name, self._on_world_info),
                t.qos_profile()))
        # steady clock: the waits it ends are wall-time ones, and in a lockstep graph on
        # use_sim_time sim time stands still until this node answers
        self.own(self.create_timer(0.05, self._release_held,
                                   clock=Clock(clock_type=ClockType.STEADY_TIME)))
        for service in model_services(self, 'learning', lambda path: self.agent.save(path),
                                      p['model_dir'], self._on_reset):
            self.own(service)
        self.diagnostics.set_model(source=p['model_dir'], learning=self.learning,
                                   mode=p['mode'])

    def _activate(self) -> str:
        # grasp first: the bridge latches the Bool into the next Twist
        self._grasp_pub = self.own_command_publisher(
            topics.GRASP.message_class(), topics.GRASP.name, topics.GRASP.qos_profile())
        self._cmd_pub = self.own_command_publisher(
            topics.CMD_VEL.message_class(), topics.CMD_VEL.name, topics.CMD_VEL.qos_profile())
        p = self.params
        return (f'docking ready: model {p["model_dir"]}, mode {p["mode"]}, learning '
                f'{"on" if self.learning else "off"}, {p["image_width"]}x{p["image_height"]} '
                'rgb8')

    def _stop(self):
        """The STOP command (a zero Twist, no grasp); frames held for a reward or for the
        trial start are dropped."""
        if self._cmd_pub is not None:
            self._publish(False, 0.0, 0.0, 0.0)
        self._grasp_pub = self._cmd_pub = None
        self._held = self._await_held = None

    def _release(self):
        self.agent = None
        self._state_sub = None
        self._states.clear()
        self.diagnostics.set_model(source='')

    def _warm_up(self, model_dir: str):
        """Steps on a synthetic landmark frame with a second copy (numba compiles now)."""
        from docking_predictor.synthetic_landmark import CameraPose, render
        copy = load_agent(model_dir)
        frame = render(CameraPose.facing(0.8, 0.0, 0.0), supersample=1)
        for _ in range(2):
            copy.step(frame, predictive=self.predictive and copy.elman is not None)

    def _warn(self, key: str, text: str):
        """Count and log a warning, throttled per kind (:class:`Warnings`), and count it in
        the diagnostics' rejected inputs."""
        self.warnings.warn(key, text, rejected=key)

    # --- parameters and services --------------------------------------------------------------
    def _set_state_subscription(self, on: bool):
        """The reward channel is subscribed while learning (and the node configured)."""
        if on and self._state_sub is None and self.agent is not None:
            t = topics.DOCKING_STATE
            self._state_sub = self.own(self.create_subscription(
                t.message_class(), t.name, guarded(self.warnings, t.name, self._on_state),
                t.qos_profile()))
        elif not on and self._state_sub is not None:
            self._owned.remove(self._state_sub)
            self.destroy_subscription(self._state_sub)
            self._state_sub = None
            self._states.clear()

    def _on_parameters(self, params):
        for param in params:
            if param.name == 'learning':
                if param.type_ != Parameter.Type.BOOL:
                    return SetParametersResult(successful=False,
                                               reason='learning must be a bool')
                self.learning = bool(param.value)
                self.diagnostics.set_model(learning=self.learning)
                self._set_state_subscription(self.learning)
                self.get_logger().info(f'Learning {"on" if self.learning else "off"}.')
        return SetParametersResult(successful=True)

    def _on_world_info(self, msg):
        info = check_record(msg, WORLD_INFO_FIELDS)     # BadField: dropped with a warning
        resets, start = info['resets'], info['header.stamp']
        self._bridge_resets = resets
        if self._awaiting is not None and resets > self._awaiting:
            self._trial_start_ns = start
            if self._await_held is not None:   # the new trial's first frame came first
                msg, _ = self._await_held
                self._await_held = None
                self._take(msg)

    def _on_reset(self, request, response):
        if self.params['await_trial_start']:
            self._awaiting = self._bridge_resets if self._bridge_resets is not None else -1
            self._trial_start_ns = None
        self._new_trial('~/reset')
        response.success = True
        response.message = f'trial {self.trials}: Elman context cleared'
        return response

    def _new_trial(self, why: str):
        self.agent.reset()
        self.trials += 1
        self._episode_over = False
        self._grasp_held = False
        self._last_stamp = None
        self.stamps.reset()
        self.get_logger().info(f'Trial {self.trials} ({why}): Elman context cleared.')

    # --- learning: the reward of a frame's step -----------------------------------------------
    def _on_state(self, msg):
        """A docking state: its fields checked (a bad one is dropped with a warning by
        :func:`~sensorimotor_common.inputs.guarded`), then paired with its frame."""
        checked = check_record(msg, STATE_FIELDS)
        state = {name: checked[name] for name in STATE_FLAGS}
        state['image_stamp_ns'] = checked['image_stamp'] if checked['has_image'] else None
        key = state['image_stamp_ns']
        if key is None:
            return                     # a step without a frame (realtime): no decision to pair
        self._states.append((int(key), state))
        if self._held is not None and stamp_to_ns(self._held[0].header.stamp) == int(key):
            msg, _ = self._held
            self._held = None
            self._answer(msg, self._pop_state(int(key)))

    def _pop_state(self, stamp_ns: int):
        for i, (key, state) in enumerate(self._states):
            if key == stamp_ns:
                del self._states[i]
                return state
        return None

    def _release_held(self):
        """A frame waited reward_timeout for its state: answer it without a reward.  A frame
        waiting for the trial start (await_trial_start) longer than AWAIT_TIMEOUT is taken as
        one of the old trial (its answer lets the bridge apply the reset)."""
        if self._await_held is not None and \
                time.monotonic() - self._await_held[1] >= AWAIT_TIMEOUT:
            msg, _ = self._await_held
            self._await_held = None
            self._take(msg)
        if self._held is None:
            return
        msg, since = self._held
        if time.monotonic() - since >= self.get_parameter('reward_timeout').value:
            self._held = None
            self._warn('reward', 'No /sim/docking/state for a frame within reward_timeout: '
                       'answered without a reward.')
            self._answer(msg, None)

    # --- the step -----------------------------------------------------------------------------
    def _on_image(self, msg):
        """One frame -> exactly one answer (in learning mode once the step's state is in).

        After ``~/reset`` with ``await_trial_start`` a frame waits (at most AWAIT_TIMEOUT) for
        the bridge to announce the new trial's start: it is either a late frame of the old
        trial (answered STOP) or the new trial's first, whose announcement may come after it.
        """
        if not self.active:
            return                     # inactive: frames are not answered
        self.diagnostics.received('image')
        if self._await_held is not None:     # a newer frame: the held one was an old one
            held, _ = self._await_held
            self._await_held = None
            self._take(held)
        if self._awaiting is not None and self._trial_start_ns is None:
            self._await_held = (msg, time.monotonic())
            return
        self._take(msg)

    def _take(self, msg):
        if self._held is not None:     # the next frame came first: answer the held one now
            held, _ = self._held
            self._held = None
            self._answer(held, None)
        if self.learning:
            state = self._pop_state(stamp_to_ns(msg.header.stamp))
            if state is None:
                self._held = (msg, time.monotonic())
                return
            self._answer(msg, state)
            return
        self._answer(msg, None)

    def _answer(self, msg, state):
        t0 = time.perf_counter()
        stamp_ns = stamp_to_ns(msg.header.stamp)
        self._frame_id = msg.header.frame_id
        if not self.stamps.check('frame', stamp_ns, monotonic=False):
            # answered (a lockstep bridge waits for it), never used, never adopted
            self._publish(False, 0.0, 0.0, 0.0)
            self.stops['bad_stamp'] = self.stops.get('bad_stamp', 0) + 1
            self.frames += 1
            self._publish_estimate(max(0, stamp_ns), None, False, 0.0, 0.0, 0.0, 'bad_frame',
                                   time.perf_counter() - t0)
            return
        if self._awaiting is not None:
            if self._trial_start_ns is None or stamp_ns < self._trial_start_ns:
                # a frame of the old trial (or the new one's before its announcement): stand
                self._publish(False, 0.0, 0.0, 0.0)
                self._publish_estimate(stamp_ns, None, False, 0.0, 0.0, 0.0, 'awaiting_trial',
                                       time.perf_counter() - t0)
                return
            self._awaiting = self._trial_start_ns = None
            self.agent.reset()         # the first frame of the new trial: start clean
            self._grasp_held = self._episode_over = False
            self._last_stamp = None
        if self._last_stamp is not None and stamp_ns < self._last_stamp:
            self._new_trial('sim time went back')
        self._last_stamp = stamp_ns
        if state is not None and self.learning and not self._episode_over:
            reward, terminal = reward_from_state(state)
            try:
                self.agent.learn(reward, terminal)
            except ValueError as exc:
                self._warn('error', f'Learning step failed: {exc}')
            self._episode_over = terminal
        decision, reason = None, ''
        frame, problem = self._frame(msg)
        if problem:
            reason = 'bad_frame'
            self._warn('frame', f'{problem}: stopping the robot.')
        else:
            try:
                decision = self.agent.step(frame, self.predictive,
                                           explore=self.learning and not self._episode_over)
                reason = decision.stop_reason
            except Exception as exc:  # noqa: BLE001 - never crash, never walk blind
                decision, reason = None, 'error'
                self._warn('error', f'Docking step failed ({type(exc).__name__}: {exc}): '
                           'stopping the robot.')
        direction = speed = turn = 0.0
        grasp = False
        if decision is not None:
            values = (decision.direction, decision.speed, decision.turn)
            if not all(math.isfinite(float(v)) for v in values):
                reason = 'nan'
            elif reason == 'grasp' or decision.grasp:
                grasp, reason = True, 'grasp'
            elif reason == '':
                direction, speed, turn = (float(v) for v in values)
            if reason == 'not_seen':
                self._warn('not_seen', 'No landmark in the frame: stopping the robot.')
            elif reason == 'nan':
                self._warn('nan', 'NaN in the docking state or command: stopping the robot.')
        held = self._grasp_held and self.params['hold_grasp']
        if held:                       # the approach ended with the grasp: keep grasping
            grasp, reason = True, 'grasp'
            direction = speed = turn = 0.0
        self._grasp_held = self._grasp_held or grasp
        self._publish(grasp, direction, speed, turn)
        if reason:
            self.stops[reason] = self.stops.get(reason, 0) + 1
        elapsed = time.perf_counter() - t0
        self.frames += 1
        self.step_times.append(elapsed)
        self.diagnostics.add_step(elapsed)
        self.diagnostics.set_value('frames answered', self.frames)
        self.diagnostics.set_value('trial', self.trials)
        self._publish_estimate(stamp_ns, decision, grasp, direction, speed, turn, reason,
                               elapsed, held)

    def _frame(self, msg):
        """Image message -> ((H, W, 3) uint8 array, '') or (None, problem sentence)."""
        p = self.params
        if msg.encoding != 'rgb8':
            return None, f'Frame encoding {msg.encoding!r}, expected rgb8'
        if (msg.width, msg.height) != (p['image_width'], p['image_height']):
            return None, (f'Frame {msg.width}x{msg.height}, expected '
                          f'{p["image_width"]}x{p["image_height"]}')
        try:
            return image_to_array(msg, 'rgb8'), ''
        except ValueError as exc:
            return None, f'Malformed frame ({exc})'

    def _publish(self, grasp: bool, direction: float, speed: float, turn: float):
        """Grasp Bool first (it is latched into the next Twist), then the Twist."""
        if grasp:
            self._grasp_pub.publish(self._bool(data=True))
        vx, vy, wz = decision_velocity(direction, speed, turn)
        t = self._twist()
        t.linear.x, t.linear.y, t.angular.z = vx, vy, wz
        self._cmd_pub.publish(t)

    def _publish_estimate(self, stamp_ns, decision, grasp, direction, speed, turn, reason,
                          elapsed, held=False):
        msg = self._estimate()
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.header.frame_id = self._frame_id
        msg.trial, msg.mode, msg.learning = self.trials, self.params['mode'], self.learning
        msg.seen = bool(decision.seen) if decision is not None else False
        for field, values in (('percept', None if decision is None else decision.percept),
                              ('predicted', None if decision is None else decision.predicted)):
            ids = getattr(msg, field)
            ids.i1, ids.i2, ids.i3 = (math.nan,) * 3 if values is None else (
                float(v) for v in values)
        c = msg.command
        c.direction, c.speed, c.turn, c.grasp = direction, speed, turn, bool(grasp)
        msg.stop_reason = STOP_REASONS.index(reason if reason in STOP_REASONS else 'error')
        msg.grasp_held = bool(held)
        msg.grasp_probability = float(decision.grasp_prob) if (
            decision is not None and math.isfinite(decision.grasp_prob)) else math.nan
        msg.step_time = float(elapsed)
        self._est_pub.publish(msg)

    def summary(self) -> str:
        """Frames answered, stops by reason and step times, as a log sentence."""
        text = f'{self.frames} frames answered, {self.trials} trial(s)'
        if self.stops:
            text += ', stops ' + ', '.join(f'{k} {v}' for k, v in sorted(self.stops.items()))
        if self.step_times:
            text += '; ' + step_times_text(self.step_times)
        return text


@entry_point(NODE_NAME, ros=True)
def main(args=None):
    """Entry point: ``docking --ros-args -p model_dir:=M -p mode:=predictive``."""
    return run_node(DockingNode, NODE_NAME, args=args, until=lambda node: node.done,
                    on_exit=print_summary('docking'))


if __name__ == '__main__':
    raise SystemExit(main())
