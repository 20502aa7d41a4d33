"""arm_guide: the person and the experimenter at the Myorobotics arm (the arm-conditioning paper,
2018), on topics.

Thin wiring around :class:`sim_bridge.arm_guidance.ArmGuide`.  It reads the world description
(``/sim/world_info``, latched) and answers each new sim-clock stamp (``/clock``, which the
bridge publishes first for every observation, reliable) exactly once, with

* ``/sim/arm/guidance`` (ArmGuidance): the hand (active, target on the wrist) and the knob;
* ``/arm/muscle_command`` (MuscleCommand): the experimenter's setpoints that changed since the
  last answer (empty when nothing changed: the answer still counts in lockstep);

both stamped with the stamp they answer.  In lockstep that is one answer per observation; in
realtime the bridge ticks its clock at the control period (50 Hz), so the guide answers at
that rate.  The plan's time is the stamp minus the trial start the world info names.  After the
plan's end it lets go (hand off) and, with ``exit_when_finished``, exits after that answer
once its readers have acknowledged it.
``/diagnostics`` (1 Hz): the time to make an answer, the clock and world info rates, answers,
repeated stamps, the plan (scenario, seed, duration) and its phase; WARN while waiting for the
world info or the guidance's subscribers, ERROR when the world cannot be guided.

Bad input never stops it (:mod:`sensorimotor_common.inputs`): a clock stamp more than
``stamp_tolerance`` after the last one answered is dropped (never adopted, so one far stamp
cannot stall the answers); one further back than that is a restarted clock and is answered;
world info that cannot be read is ignored; each with a throttled warning, counted as rejected
on ``/diagnostics``.
"""
from __future__ import annotations

import json
import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from sensorimotor_common import topics
from sensorimotor_common.cli import entry_point
from sensorimotor_common.inputs import check_record, Field, FirstInputHold, guarded, Warnings
from sensorimotor_common.node_runner import run_until_done
from sensorimotor_common.parameters import declare
from sim_bridge.node_parameters import ARM_GUIDE_PARAMETERS

NODE_NAME = 'arm_guide'
WARN_PERIOD = 5.0

PARAMETERS = ARM_GUIDE_PARAMETERS
CLOCK_FIELDS = (Field('clock', 'stamp'),)
WORLD_INFO_FIELDS = (Field('header.stamp', 'stamp'),)


def world_description(msg) -> dict:
    """The world's ``describe()`` (plus ``bridge``) from a /sim/world_info message: the JSON of
    a std_msgs/String, or the typed message through ``sensorimotor_common.world_info``."""
    if hasattr(msg, 'data'):
        return json.loads(msg.data)
    from sensorimotor_common.world_info import to_description
    return to_description(msg)


class ArmGuideNode(Node):
    """World info and clock in; guidance and muscle commands out, once per stamp."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.params = declare(self, PARAMETERS)
        self.done = False
        self.answers = 0
        self.repeats = 0              # stamps seen again (not answered twice)
        self._phase = ''
        self.guide = None
        self._sender = None
        self._trial_start_ns = 0
        self._last_ns = None
        self._pending = None          # clock stamp that arrived before the world description
        self._activity = None
        self._ended = False
        self.warnings = Warnings(self, WARN_PERIOD)
        self._tolerance_ns = int(round(self.params['stamp_tolerance'] * 1e9))
        from sim_bridge import arm_io
        self._io = arm_io
        self._guidance_pub = self.create_publisher(
            topics.ARM_GUIDANCE.message_class(), topics.ARM_GUIDANCE.name,
            topics.ARM_GUIDANCE.qos_profile())
        self._muscle_pub = self.create_publisher(
            topics.ARM_MUSCLE_COMMAND.message_class(), topics.ARM_MUSCLE_COMMAND.name,
            topics.ARM_MUSCLE_COMMAND.qos_profile())
        self.create_subscription(topics.WORLD_INFO.message_class(), topics.WORLD_INFO.name,
                                 guarded(self.warnings, topics.WORLD_INFO.name,
                                         self._on_world_info), topics.WORLD_INFO.qos_profile())
        self.create_subscription(topics.CLOCK.message_class(), topics.CLOCK.name,
                                 guarded(self.warnings, topics.CLOCK.name, self._on_clock),
                                 topics.CLOCK.qos_profile())
        # wall-clock retry of a held first stamp (in lockstep sim time waits for the answer)
        self._first = FirstInputHold(self, self._guidance_pub,
                                     self.params['wait_for_command_subscribers'], self._on_clock,
                                     'answer', WARN_PERIOD)
        self.create_timer(0.05, self._first.release, clock=Clock(clock_type=ClockType.STEADY_TIME))
        p = self.params
        from sensorimotor_common.diagnostics import NodeDiagnostics
        self.diagnostics = NodeDiagnostics(self, update=self._update_diagnostics)
        self.diagnostics.set_model(scenario=p['scenario'], seed=p['seed'], plan='none yet')
        self.diagnostics.set_warning(f'waiting for {topics.WORLD_INFO.name}')
        self.get_logger().info(
            f'arm_guide ready: scenario {p["scenario"]}, seed {p["seed"]}, waiting for '
            f'{topics.WORLD_INFO.name}')

    def _on_world_info(self, msg):
        """Build the plan for the arm described (once); follow the trial start at resets."""
        self.diagnostics.received('world_info')
        try:
            if not hasattr(msg, 'data'):
                check_record(msg, WORLD_INFO_FIELDS)
            description = world_description(msg)
            if not isinstance(description, dict):
                raise ValueError('not a description')
        except (ValueError, KeyError, TypeError, AttributeError, IndexError,
                ImportError) as exc:
            self.warnings.warn('world_info', f'World info not understood ({exc}); still '
                               'waiting.', rejected='world info not understood')
            return
        start = int((description.get('bridge') or {}).get('trial_start_ns', 0) or 0)
        if self.guide is not None:
            if start != self._trial_start_ns:
                self._trial_start_ns = start
                self._sender = self._new_sender()
                self.get_logger().info(f'New trial from {start / 1e9:.3f} s: the plan restarts.')
            return
        from sim_bridge.arm_guidance import ArmGuide
        p = self.params
        try:
            self.guide = ArmGuide(
                p['scenario'], description, seed=p['seed'],
                teach_until=None if p['teach_until'] < 0 else p['teach_until'],
                stimulus_strength=p['stimulus_strength'],
                test_strengths=tuple(p['test_strengths']),
                duration=p['duration'] or None)
        except ValueError as exc:
            self.diagnostics.set_error(f'cannot guide this world: {exc}')
            self.get_logger().error(f'Cannot guide this world: {exc}',
                                    throttle_duration_sec=WARN_PERIOD)
            return
        self.diagnostics.set_error('')
        self.diagnostics.set_warning('')
        self._trial_start_ns = start
        self._sender = self._new_sender()
        g = self.guide
        extra = ''
        if g.lifts:
            extra = f', {len(g.lifts)} lifts'
        if g.repetitions:
            extra = f', {len(g.repetitions)} repetitions'
        if g.test_start is not None:
            extra += (f', test phase from {g.test_start:g} s with strengths '
                      f'{list(g.test_strengths)}')
        self.get_logger().info(f'Guiding {g.scenario} for {g.duration:.2f} s (seed {g.seed}'
                               f'{extra}).')
        self.diagnostics.set_model(plan=f'{g.scenario}, {g.duration:.2f} s{extra}')
        if self._pending is not None:
            pending, self._pending = self._pending, None
            self._on_clock(pending)

    @staticmethod
    def _new_sender():
        from sim_bridge.arm_guidance import CommandSender
        return CommandSender()

    def _on_clock(self, msg):
        """Answer a new stamp (each once)."""
        self.diagnostics.received('clock')
        if self.done:
            return
        if self.guide is None:
            self._pending = msg
            return
        if self.answers == 0 and self._first.hold(msg):
            return                # a reliable answer sent now would miss the late subscriber
        ns = check_record(msg, CLOCK_FIELDS)['clock']
        if not self._admit(ns):
            return
        self._last_ns = ns
        t = (ns - self._trial_start_ns) * 1e-9
        with self.diagnostics.step():
            sample = self.guide.at(t)
            changes = self._sender.changes(sample.muscles)
            self._muscle_pub.publish(self._io.muscle_command_message(changes, ns))
            self._guidance_pub.publish(self._io.guidance_message(sample.guidance(), ns))
        self.answers += 1
        self._phase = f'{sample.phase}: {sample.activity}'
        self._log_activity(sample, changes)
        if sample.phase == 'end':
            if not self._ended:
                self._ended = True
                self.get_logger().info(f'Finished the plan at t = {t:.2f} s after '
                                       f'{self.answers} answers.')
            if self.params['exit_when_finished']:
                self.done = True      # run_node waits for the readers' acknowledgements

    def _update_diagnostics(self):
        d = self.diagnostics
        d.set_value('answers', self.answers)
        d.set_value('repeated stamps', self.repeats)
        d.set_value('phase', self._phase or 'not started')
        if self.guide is not None and self.answers == 0 and self._first.missing():
            d.set_warning(f'waiting for {self._first.missing()} more '
                          f'{topics.ARM_GUIDANCE.name} subscriber(s)')
        elif self.guide is not None:
            d.set_warning('finished the plan' if self._ended else '')

    def _admit(self, ns: int) -> bool:
        """True for a clock stamp to answer: after the last one answered, and at most
        ``stamp_tolerance`` after it (a far one is dropped, never adopted); one further back
        than the tolerance is a restarted clock."""
        last, tol = self._last_ns, self._tolerance_ns
        if last is None:
            return True
        if tol <= 0:
            return self._new_stamp(ns)
        if ns > last + tol:
            self.warnings.warn('stamp_clock', f'Clock stamp {ns * 1e-9:.3f} s is '
                               f'{(ns - last) * 1e-9:.3g} s after the last answered '
                               f'({last * 1e-9:.3f} s; stamp_tolerance {tol * 1e-9:g} s): '
                               'dropped.', rejected='clock: stamp ahead of the clock')
            return False
        if ns < last - tol:
            self.warnings.warn('clock_back', f'Clock went back from {last * 1e-9:.3f} s to '
                               f'{ns * 1e-9:.3f} s: a restarted clock, answered.')
            return True
        return self._new_stamp(ns)

    def _new_stamp(self, ns: int) -> bool:
        """False (and counted) for a repeat, or the bridge's closing republication."""
        if ns <= self._last_ns:
            self.repeats += 1
            return False
        return True

    def _log_activity(self, sample, changes):
        label = f'{sample.phase}:{sample.activity}'
        if len(changes) > 3:
            from sim_bridge.worlds.arm_model import MODE_NAMES
            modes = ', '.join(f'{sum(m == k for m in changes.modes)} {name}'
                              for k, name in MODE_NAMES.items() if k in changes.modes)
            self.get_logger().info(f't = {sample.time:.2f} s: muscle units set ({modes}).')
        if label != self._activity and sample.activity not in ('pause', 'stimulus'):
            self.get_logger().info(f't = {sample.time:.2f} s: {sample.phase} phase, '
                                   f'{sample.activity}.')
        self._activity = label


@entry_point(NODE_NAME, ros=True)
def main(args=None):
    """Entry point: ``arm_guide --ros-args -p use_sim_time:=true -p scenario:=lifts``."""
    return run_until_done(ArmGuideNode, NODE_NAME,
                          lambda node: f'arm_guide done after {node.answers} answers.', args=args)


if __name__ == '__main__':
    sys.exit(main())
