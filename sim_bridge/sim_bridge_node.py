"""sim_bridge: the rclpy node that runs a pybullet world behind robot topics and owns sim time.

It loads a world by name (``sim_bridge.worlds``), publishes ``/clock`` and the world's sensors,
and applies the commands it receives.  Two modes:

``realtime``
    A steady wall-clock timer advances physics at ``odom_rate``; the camera renders at
    ``camera_rate``.  A command is kept at most ``command_timeout`` seconds, then the robot stops.
``lockstep``
    The observation of step k is published (clock first, then sensors); sim time advances one
    control period only when a command arrives after that publication, or when
    ``lockstep_timeout`` wall seconds pass (then the last command is kept, with a warning).
    Same seed, same commands -> same run, as fast as the machine allows.

Worlds whose commands carry a header stamp (the arm, ``sim_bridge/arm_io.py``: muscle
commands and the person's guidance on two topics) follow the stamped lockstep rule: the
observation of step k is answered once by every matched publisher of each command topic
(messages stamped with the observation's stamp); sim time advances when all have answered, or
after ``lockstep_timeout``.  Their commands accumulate between steps (a muscle unit keeps its
setpoint until told otherwise), the realtime tick is the world's control period, and in
realtime a hand left on the arm without guidance for ``command_timeout`` is let go.

Bad input never stops the node: a non-finite command stops the robot, an over-limit command is
clamped by the world; both with a throttled warning.  A world with a grasp signal (docking,
``sim_bridge/docking_io.py``) also subscribes its Bool: the last one received is latched into the
next command and never releases a lockstep step by itself.

``/sim/reset`` (sensorimotor_interfaces/ResetTrial) starts the next trial in the same graph, in
one call: the request names the seed (``SEED_NEXT``: ``seed`` + the number of resets so far + 1)
and, for worlds whose ``reset`` takes one (docking), the start pose (``set_start_pose`` false:
the world's random start); the response says what was set (seed, start pose, resets, whether
it waits for the next lockstep step).  World info is republished, and the next
observation is the new trial's first.  Sim time on ``/clock`` and in every stamp runs on across
resets (a bag over several trials stays monotonic): the new trial starts one step after the
old one's last observation, and the world info's stamp (``bridge.trial_start_ns``) names that
start (trial time = stamp - trial start).  In lockstep the reset takes the place of the next step:
the command answering the old trial's last observation is dropped.
"""
from __future__ import annotations

import dataclasses
import importlib
import math
import inspect
import os
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensorimotor_interfaces.srv import ResetTrial

from sensorimotor_common import topics
from sensorimotor_common.cli import entry_point
from sensorimotor_common.inputs import guarded, Warnings
from sensorimotor_common.node_runner import run_node
from sensorimotor_common.parameters import declare
from sim_bridge.node_parameters import BRIDGE_PARAMETERS
from sim_bridge.worlds import world_class, WORLDS

NODE_NAME = 'sim_bridge'
# name of a world -> module turning its observations into messages and messages into commands
WORLD_IO = {'corridor': 'sim_bridge.corridor_io', 'docking': 'sim_bridge.docking_io',
            'arm': 'sim_bridge.arm_io'}
WARN_PERIOD = 5.0  # s between repeats of a throttled warning
# lockstep: wall seconds of quiet after discovery before the first observation goes out
SETTLE_TIME = 0.3

PARAMETERS = BRIDGE_PARAMETERS


class BridgeNode(Node):
    """Runs one world; see the module docstring for the modes and the topics."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.finished = False
        self._client = None
        p = declare(self, PARAMETERS)
        self.params = p
        self._io = _world_io(p['world'])  # ValueError for an unknown world, before pybullet
        cls = world_class(p['world'])
        import pybullet
        self._p = pybullet
        if p['gui']:
            if not os.environ.get('DISPLAY'):
                # pybullet would end the whole process from C ("cannot connect to X server")
                raise ValueError('gui:=true needs a display but DISPLAY is not set; use '
                                 'gui:=false (headless)')
            self._client = pybullet.connect(pybullet.GUI)
            if self._client < 0:
                raise ValueError('cannot open the pybullet GUI (no display?); use gui:=false')
        else:
            self._client = pybullet.connect(pybullet.DIRECT)
        try:
            self.world = cls(self._client, seed=p['seed'], image_width=p['image_width'],
                             image_height=p['image_height'],
                             # world-specific parameters (docking: latency), only for their world
                             **getattr(self._io, 'world_arguments', lambda _: {})(p))
            self.control_period = p['control_period'] or float(self.world.control_period)
            substeps = self.control_period * float(self.world.physics_rate)
            if abs(substeps - round(substeps)) > 1e-6:
                raise ValueError(f'control_period {self.control_period:g} s is not a multiple '
                                 f'of the physics step 1/{self.world.physics_rate:g} s')
        except Exception:
            pybullet.disconnect(physicsClientId=self._client)
            self._client = None
            raise
        self.description = self.world.describe()
        self._msg_args = self._io.message_arguments(self.description)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)

        self._pubs = {t.name: self.create_publisher(t.message_class(), t.name, t.qos_profile(),
                                                    qos_overriding_options=t.qos_overriding())
                      for t in self._io.PUBLISHED_TOPICS}
        # worlds with a grasp signal (docking): the last Bool is latched into the next command.
        # Created before the command subscription: the executor serves ready subscriptions in
        # creation order, so a Bool and a Twist that arrive together are taken Bool first.
        grasp = getattr(self._io, 'GRASP_TOPIC', None)
        self._grasp = False
        self.warnings = Warnings(self, WARN_PERIOD)
        self._grasp_sub = None if grasp is None else self.create_subscription(
            grasp.message_class(), grasp.name,
            guarded(self.warnings, grasp.name, self._on_grasp), grasp.qos_profile())
        self._stamped = bool(getattr(self._io, 'STAMPED_COMMANDS', False))
        if self._stamped:
            # one subscription per command topic; answers to the current observation counted
            self._cmd_subs = {t.name: self.create_subscription(
                t.message_class(), t.name,
                guarded(self.warnings, t.name,
                        lambda msg, name=t.name: self._on_stamped_command(name, msg)),
                t.qos_profile())
                for t in self._io.COMMAND_TOPICS}
            self._answers = {name: 0 for name in self._cmd_subs}
            self._obs_stamp_ns = 0
            self._guidance_time = None
            self._cmd_sub = self._cmd_subs[self._io.COMMAND_TOPIC.name]
        else:
            cmd = self._io.COMMAND_TOPIC
            self._cmd_sub = self.create_subscription(cmd.message_class(), cmd.name,
                                                     guarded(self.warnings, cmd.name,
                                                             self._on_command),
                                                     cmd.qos_profile())
        self._command = self._io.zero_command()
        self._command_time = None     # wall time of the last finite command (realtime timeout)
        self.steps = 0
        self.timeouts = 0
        self.round_trips = []         # lockstep: wall s from observation out to command in
        self.resets = 0               # /sim/reset calls that took effect
        self.trial_seed = p['seed']
        self._reset_pending = None    # lockstep: (seed, start pose) to apply instead of a step
        self._trial_start_ns = 0      # sim time of this trial's start: stamps = it + world time
        self._reset_srv = self.create_service(ResetTrial, topics.SIM_RESET_SERVICE,
                                              self._on_reset)
        self._obs = self.world.reset(seed=p['seed'])
        self._publish_world_info()
        # worlds whose message module has no static frames yet publish none
        for topic, msg in getattr(self._io, 'static_messages', lambda _: [])(self.description):
            self._pubs[topic.name].publish(msg)        # latched: /tf_static, /robot_description

        self._wall_start = time.monotonic()
        if p['mode'] == 'lockstep':
            self._awaiting = False    # observation of the current step out, command not yet in
            self._started = False
            self._discovery_start = time.monotonic()
            self._matched_since = None
            self._timer = self.create_timer(0.01, self._lockstep_tick, clock=self._steady)
        else:
            rate = getattr(self._io, 'realtime_rate', lambda params, world: params['odom_rate'])(
                p, self.world)
            self._substeps = max(1, round(self.world.physics_rate / rate))
            self._tick_dt = self._substeps / float(self.world.physics_rate)
            self._next_frame = self._obs.time
            self._publish_observation(self._obs)
            self._timer = self.create_timer(self._tick_dt, self._realtime_tick,
                                            clock=self._steady)
        from sensorimotor_common.diagnostics import NodeDiagnostics
        self.diagnostics = NodeDiagnostics(self, hardware_id=f'pybullet {p["world"]} world',
                                           update=self._update_diagnostics)
        self.diagnostics.set_value('world', p['world'])
        self.diagnostics.set_value('mode', p['mode'])
        self.get_logger().info(
            f'sim_bridge ready: world {p["world"]}, mode {p["mode"]}, seed {p["seed"]}, '
            + (f'{p["image_width"]}x{p["image_height"]} camera, '
               if hasattr(self.world, 'camera') else '')
            + f'control period {self.control_period:g} s, {"GUI" if p["gui"] else "DIRECT"}')

    # --- commands -----------------------------------------------------------------------------
    def _on_command(self, msg):
        """Store the command (stop on NaN/inf); in lockstep it releases the waiting step."""
        try:
            if self._grasp_sub is not None:
                command = self._io.command_from_message(msg, grasp=self._grasp)
                self._grasp = False
            else:
                command = self._io.command_from_message(msg)
        except (ValueError, OverflowError):
            command = None      # a command the world cannot take: stop (and step on)
        self.diagnostics.received('cmd_vel')
        if command is None:
            self.diagnostics.rejected('non-finite command')
            self.get_logger().warning('Non-finite command on /cmd_vel: stopping the robot.',
                                      throttle_duration_sec=WARN_PERIOD)
            command = self._io.zero_command()
        self._command = command
        self._command_time = time.monotonic()
        if self.params['mode'] == 'lockstep' and self._awaiting and not self.finished:
            self.round_trips.append(self._command_time - self._wait_start)
            self._lockstep_step()

    def _on_grasp(self, msg):
        """Latch the grasp signal; the next command carries it (it never releases a step)."""
        self._grasp = bool(msg.data)

    def _on_stamped_command(self, topic_name: str, msg):
        """Fold a stamped command into the pending one; count it if it answers the current
        observation, and step once every matched publisher has answered (lockstep).  A
        message stamped more than ``stamp_tolerance`` ahead of the current observation (the
        bridge's own sim clock) is dropped with a throttled warning."""
        stamp_ns = self._io.stamp_ns_of(msg)
        now_ns = self._trial_start_ns + int(round(self._obs.time * 1e9))
        tol_ns = int(round(self.params['stamp_tolerance'] * 1e9))
        if tol_ns > 0 and stamp_ns - now_ns > tol_ns:
            self.warnings.warn('stamp_clock', f'{topic_name}: stamp {stamp_ns * 1e-9:.3f} s is '
                               f'{(stamp_ns - now_ns) * 1e-9:.3g} s ahead of the sim clock '
                               f'({now_ns * 1e-9:.3f} s; stamp_tolerance '
                               f'{tol_ns * 1e-9:g} s): dropped.',
                               rejected=f'{topic_name}: stamp ahead of the clock')
            return
        try:
            self._command, problems = self._io.merge(self._command, topic_name, msg)
        except (TypeError, ValueError, AttributeError) as exc:
            problems = [f'{topic_name} message not understood ({exc}): ignored']
        for text in problems:
            self.warnings.warn(f'command {topic_name}', text,
                               rejected=f'{topic_name}: dropped' if 'dropped' in text else None)
        now = time.monotonic()
        self._command_time = now
        if topic_name == self._io.COMMAND_TOPICS[-1].name:
            self._guidance_time = now
        if self.params['mode'] != 'lockstep' or not self._awaiting or self.finished:
            return
        if self._io.stamp_ns_of(msg) == self._obs_stamp_ns:
            self._answers[topic_name] += 1
        if self._all_answered():
            self.round_trips.append(now - self._wait_start)
            self._lockstep_step()

    def _answer_counts(self) -> str:
        """'arm/muscle_command 1 of 2 publishers answered, ...' for the current observation."""
        return ', '.join(f'{name} {self._answers[name]} of {sub.get_publisher_count()} '
                         'publishers answered' for name, sub in self._cmd_subs.items())

    def _all_answered(self) -> bool:
        """Every matched publisher of every command topic answered this observation (and
        there is at least one publisher)."""
        counts = {name: sub.get_publisher_count() for name, sub in self._cmd_subs.items()}
        return sum(counts.values()) > 0 and all(self._answers[name] >= n
                                                for name, n in counts.items())

    # --- lockstep -----------------------------------------------------------------------------
    def _lockstep_tick(self):
        """Start once the graph is discovered; keep the last command when a step times out."""
        if self.finished:
            return
        if not self._started:
            if self._discovered() or (time.monotonic() - self._discovery_start
                                      > self.params['discovery_timeout']):
                if not self._discovered():
                    self.get_logger().warning(
                        'Discovery timeout: starting without all expected peers.')
                self._started = True
                self._publish_step()
            return
        if self._awaiting and self._stamped and self._all_answered():
            self.round_trips.append(time.monotonic() - self._wait_start)
            self._lockstep_step()
            return
        if self._awaiting and (time.monotonic() - self._wait_start
                               > self.get_parameter('lockstep_timeout').value):
            self.get_logger().warning(
                f'No command within lockstep_timeout for step {self.steps}: keeping the last '
                'command' + (f' ({self._answer_counts()})' if self._stamped else '') + '.',
                throttle_duration_sec=WARN_PERIOD)
            self.timeouts += 1
            self.diagnostics.rejected('no command within lockstep_timeout')
            self._lockstep_step()

    def _discovered(self) -> bool:
        p = self.params
        subs = self._cmd_subs.values() if self._stamped else (self._cmd_sub,)
        readers = min(self._pubs[t.name].get_subscription_count()
                      for t in self._io.WAITED_TOPICS)
        ok = (sum(sub.get_publisher_count() for sub in subs) >= p['wait_for_command_publishers']
              and readers >= p['wait_for_subscribers'])
        if not ok:
            self._matched_since = None
            return False
        if self._matched_since is None:
            self._matched_since = time.monotonic()
        needs_settle = p['wait_for_command_publishers'] or p['wait_for_subscribers']
        return not needs_settle or time.monotonic() - self._matched_since >= SETTLE_TIME

    def _lockstep_step(self):
        """Advance one control period under the current command and publish the result."""
        self._awaiting = False
        if self._reset_pending is not None:
            self._reset_world(*self._reset_pending)
            self._publish_step()
            return
        self._advance(self.control_period, render=True)
        if not self._limit_reached():
            self._publish_step()

    def _publish_step(self):
        if self._stamped:
            self._obs_stamp_ns = self._trial_start_ns + int(round(self._obs.time * 1e9))
            self._answers = {name: 0 for name in self._answers}
        self._publish_observation(self._obs)
        self._awaiting = True
        self._wait_start = time.monotonic()

    # --- realtime -----------------------------------------------------------------------------
    def _realtime_tick(self):
        """One physics tick under the current command; stop it once it is too old."""
        if self.finished:
            return
        timeout = self.get_parameter('command_timeout').value
        if self._stamped:
            hand = getattr(self._obs, 'hand_active', False)
            if (hand and self._guidance_time is not None
                    and time.monotonic() - self._guidance_time > timeout):
                self.get_logger().warning(
                    f'No {self._io.COMMAND_TOPICS[-1].name} within command_timeout: the hand '
                    'lets go of the arm.', throttle_duration_sec=WARN_PERIOD)
                # muscle setpoints received meanwhile still apply
                self._command = dataclasses.replace(
                    self._command, guidance=self._io.zero_command().guidance)
                self._guidance_time = None
        elif (self._command_time is not None and not self._io.is_zero(self._command)
                and time.monotonic() - self._command_time > timeout):
            self.get_logger().warning('No /cmd_vel within command_timeout: stopping the robot.',
                                      throttle_duration_sec=WARN_PERIOD)
            self._command = self._io.zero_command()
        render = self._obs.time + 1e-9 >= self._next_frame
        if render:
            self._next_frame += 1.0 / self.params['camera_rate']
            self._next_frame = max(self._next_frame, self._obs.time)
        self._advance(self._tick_dt, render=render)
        self._publish_observation(self._obs)
        self._limit_reached()

    # --- trials -------------------------------------------------------------------------------
    def _on_reset(self, request, response):
        """/sim/reset: re-seed and restart the world (deferred to the next step in lockstep)."""
        try:
            if self.finished:
                raise ValueError('the run has ended (max_steps or duration reached)')
            seed = int(request.seed)
            if seed == ResetTrial.Request.SEED_NEXT:
                seed = self.params['seed'] + self.resets + 1
            elif seed < 0:
                raise ValueError(f'seed must be >= 0 or SEED_NEXT ({ResetTrial.Request.SEED_NEXT})'
                                 f', got {seed}')
            start = None
            if request.set_start_pose:
                start = tuple(float(v) for v in (request.start_pose.x, request.start_pose.y,
                                                 request.start_pose.theta))
                if not all(math.isfinite(v) for v in start):
                    raise ValueError(f'start_pose must be finite, got {list(start)}')
                if 'start_pose' not in inspect.signature(self.world.reset).parameters:
                    raise ValueError(f'world {self.params["world"]} takes no start_pose')
        except ValueError as exc:
            self.get_logger().warning(f'/sim/reset refused: {exc}')
            response.success, response.message = False, str(exc)
            response.resets = self.resets
            response.start_pose.x = response.start_pose.y = response.start_pose.theta = math.nan
            return response
        if self.params['mode'] == 'lockstep' and self._started and self._awaiting:
            self._reset_pending = (seed, start)
            response.deferred = True
            response.message = f'trial seed {seed}: reset in place of the next step'
            response.resets = self.resets + 1
        else:
            self._reset_world(seed, start)
            if self.params['mode'] != 'lockstep':
                self._next_frame = self._obs.time
                self._publish_observation(self._obs)
            response.message = f'trial seed {seed}: reset'
            response.resets = self.resets
        response.success = True
        response.seed = seed
        response.start_pose_set = start is not None
        if start is None:
            start = (self.description.get('robot') or {}).get('start_pose') \
                if not response.deferred else None
        if start is not None and len(start) == 3:
            response.start_pose.x, response.start_pose.y, response.start_pose.theta = (
                float(v) for v in start)
        else:
            response.start_pose.x = response.start_pose.y = response.start_pose.theta = math.nan
        return response

    def _reset_world(self, seed: int, start):
        """Reset the world for a new trial; stop the robot; republish the world info."""
        self._reset_pending = None
        kwargs = {} if start is None else {'start_pose': start}
        step = self.control_period if self.params['mode'] == 'lockstep' else self._tick_dt
        self._trial_start_ns += int(round((self._obs.time + step) * 1e9))
        self._obs = self.world.reset(seed=seed, **kwargs)
        self.trial_seed = seed
        self.resets += 1
        self._command = self._io.zero_command()
        self._command_time = None
        self._grasp = False
        if self._stamped:
            self._guidance_time = None
        self.description = self.world.describe()
        self._publish_world_info()
        self.get_logger().info(f'Trial {self.resets}: reset with seed {seed}'
                               + ('' if start is None else f', start pose {list(start)}'))

    # --- common -------------------------------------------------------------------------------
    def _advance(self, dt: float, render: bool):
        requested = self._command
        with self.diagnostics.step():
            self._obs = self.world.step(requested, dt=dt, render=render)
        self.steps += 1
        if self._stamped:
            # the world keeps what was applied; what comes next accumulates from nothing
            self._command = self._io.consumed(requested)
            notes = self._io.adjustments(requested, self._obs)
            if notes:
                self.diagnostics.rejected('command adjusted by the world')
                self.get_logger().warning(
                    f'Command {self._io.describe_command(requested)} adjusted: '
                    + '; '.join(notes) + '.', throttle_duration_sec=WARN_PERIOD)
        elif self._io.was_clamped(requested, self._obs.applied):
            self.diagnostics.rejected('command over the limits (clamped)')
            self.get_logger().warning(
                f'Command {self._io.describe_command(requested)} is over the limits: clamped '
                f'to {self._io.describe_command(self._obs.applied)}.',
                throttle_duration_sec=WARN_PERIOD)

    def _limit_reached(self) -> bool:
        p = self.params
        if (p['max_steps'] and self.steps >= p['max_steps']) or (
                p['duration'] and self._obs.time + 1e-9 >= p['duration']):
            if self.params['mode'] == 'lockstep':
                self._publish_observation(self._obs)
            self.finished = True
            self._awaiting = False
            self.diagnostics.set_warning('finished: step/duration limit reached')
            self.diagnostics.publish()
            self.get_logger().info(f'Reached the step/duration limit after {self.steps} steps.')
            return True
        return False

    def _on_graph_clock(self, obs):
        """The observation with its times on the graph's clock (trial start + world time)."""
        if not self._trial_start_ns:
            return obs
        start = self._trial_start_ns / 1e9
        changes = {'time': obs.time + start}
        if getattr(obs, 'image_time', None) is not None:
            changes['image_time'] = obs.image_time + start
        if 'trial_start' in {f.name for f in dataclasses.fields(obs)}:
            changes['trial_start'] = start
        return dataclasses.replace(obs, **changes)

    def _publish_observation(self, obs):
        obs = self._on_graph_clock(obs)
        for topic, msg in self._io.observation_messages(obs, *self._msg_args):
            self._pubs[topic.name].publish(msg)

    def _publish_world_info(self):
        p = self.params
        bridge = {'mode': p['mode'], 'seed': p['seed'], 'control_period': self.control_period,
                  'image_width': p['image_width'], 'image_height': p['image_height'],
                  'trial_seed': self.trial_seed, 'resets': self.resets,
                  'trial_start_ns': self._trial_start_ns}
        topic = self._io.WORLD_INFO_TOPIC
        self._pubs[topic.name].publish(self._io.world_info(self.description, bridge))

    def round_trip_ms(self) -> dict:
        """Lockstep observation -> command round trip: median, p90, p99, max in ms (empty
        before the first answered step)."""
        if not self.round_trips:
            return {}
        rt = sorted(self.round_trips)
        pick = {q: rt[min(len(rt) - 1, int(q * len(rt)))] * 1e3 for q in (0.5, 0.9, 0.99)}
        return {'median': pick[0.5], 'p90': pick[0.9], 'p99': pick[0.99], 'max': rt[-1] * 1e3}

    def _update_diagnostics(self):
        d = self.diagnostics
        wall = time.monotonic() - getattr(self, '_wall_start', time.monotonic())
        d.set_value('sim time (s)', float(self._obs.time) + self._trial_start_ns * 1e-9)
        d.set_value('real time factor', self._obs.time / wall if wall > 0 else math.nan)
        d.set_value('trial seed', self.trial_seed)
        d.set_value('resets', self.resets)
        d.set_value('lockstep timeouts', self.timeouts)
        for key, value in self.round_trip_ms().items():
            d.set_value(f'round trip {key} (ms)', value)
        d.set_value('round trips', len(self.round_trips))

    def rate_summary(self) -> str:
        """Steps, sim time and wall time so far, as a log sentence."""
        wall = time.monotonic() - self._wall_start
        rate = self.steps / wall if wall > 0 else math.nan
        text = (f'{self.steps} steps, {self._obs.time:.3f} s sim time in {wall:.2f} s wall '
                f'({rate:.2f} steps/s, {self._obs.time / wall if wall else math.nan:.2f}x '
                'real time)')
        rt = self.round_trip_ms()
        if rt:
            text += (f'; observation -> command round trip median {rt["median"]:.1f} ms, p90 '
                     f'{rt["p90"]:.1f} ms, p99 {rt["p99"]:.1f} ms, max {rt["max"]:.1f} ms over '
                     f'{len(self.round_trips)} steps, {self.timeouts} timeouts')
        return text

    def destroy_node(self):
        if self._client is not None:
            try:
                self.world.close()
            except Exception:  # noqa: BLE001 - closing must not mask the shutdown
                pass
            try:
                self._p.disconnect(physicsClientId=self._client)
            except Exception:  # noqa: BLE001
                pass
            self._client = None
        return super().destroy_node()


def _world_io(name: str):
    """The message module of a world; ValueError naming the known worlds otherwise."""
    if name not in WORLDS or name not in WORLD_IO:
        raise ValueError(f'unknown world {name!r}; known worlds: '
                         f'{", ".join(sorted(set(WORLDS) & set(WORLD_IO)))}')
    return importlib.import_module(WORLD_IO[name])


@entry_point(NODE_NAME, ros=True)
def main(args=None):
    """Entry point: ``sim_bridge --ros-args -p world:=corridor -p mode:=lockstep ...``."""
    def summary(node):
        word = 'done' if node.finished else 'stopped'
        # print, not the logger: the context may be shut down already
        print(f'sim_bridge {word}: {node.rate_summary()}.', file=sys.stderr, flush=True)
    return run_node(BridgeNode, NODE_NAME, args=args, until=lambda node: node.finished,
                    on_exit=summary)


if __name__ == '__main__':
    sys.exit(main())
