"""corridor_demonstrator: the teleoperator stand-in, driving the corridor route on /cmd_vel.

It reads the world description (/sim/world_info, latched) and the true pose
(/sim/ground_truth/pose), and samples a command once per ``sample_period`` of sim time (1 Hz
as in the Nav-HTM paper): with ``operator:=perception`` (default) from
:class:`~sim_bridge.corridor_demonstrator.CorridorOperator`, which reads the colour and depth
frames of the pose's stamp (/camera/color/image_raw, /camera/depth/image_raw: the ROI minimum
depth and the landmark bearing the Nav-HTM encoder perceives), the pose only timing the
sample; with ``operator:=pose`` from
:class:`~sim_bridge.corridor_demonstrator.CorridorDemonstrator` on the true pose.  Sampling is
driven by the pose stamps, so in lockstep it answers each new observation exactly once and in
realtime it answers once a second.  When
the route is finished it publishes a zero command, then exits (``exit_when_finished``) or keeps
answering with zeros.  A pose with a non-finite field or a stamp more than
``stamp_tolerance`` from the node's clock is dropped with a throttled warning (never
adopted as the last sample's stamp); world info that cannot be read is ignored.
"""
from __future__ import annotations

import sys

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from sensorimotor_common import topics
from sensorimotor_common.cli import entry_point
from sensorimotor_common.conversions import quaternion_to_yaw
from sensorimotor_common.inputs import check_record, Field, FirstInputHold, guarded, StampGuard, \
    Warnings
from sensorimotor_common.node_runner import run_until_done
from sensorimotor_common.parameters import declare
from sim_bridge.node_parameters import DEMONSTRATOR_PARAMETERS

NODE_NAME = 'corridor_demonstrator'
WARN_PERIOD = 5.0
FRAMES_KEPT = 8       # colour / depth frames kept per stream while their partner is awaited

PARAMETERS = DEMONSTRATOR_PARAMETERS

# the fields of a geometry_msgs/PoseStamped the demonstrator reads
POSE_FIELDS = (Field('header.stamp', 'stamp'),) + tuple(
    Field(f'pose.{part}.{axis}', 'float', -1e6, 1e6)
    for part, axes in (('position', 'xyz'), ('orientation', 'xyzw')) for axis in axes)


def behaviour_of(linear: float, angular: float) -> str:
    """What a command does: 'stop', 'forward', 'turn left'/'turn right', 'arc left'/'arc right'
    (driving while turning faster than a 0.1 rad/s steering nudge), 'reverse'."""
    if abs(linear) < 1e-3:
        if abs(angular) < 1e-3:
            return 'stop'
        return 'turn left' if angular > 0 else 'turn right'
    if linear < 0:
        return 'reverse'
    if abs(angular) >= 0.1:
        return 'arc left' if angular > 0 else 'arc right'
    return 'forward'


class CorridorDemonstratorNode(Node):
    """Pose in, Twist out, once per sample period of sim time."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.params = declare(self, PARAMETERS)
        self.done = False
        self.finished = False
        self.commands = 0
        self._demo = None
        self._pending = None          # pose that arrived before the world description
        self._last_ns = None          # stamp of the last answered pose
        self._stop_sent = False
        self._behaviour = None
        self.warnings = Warnings(self, WARN_PERIOD)
        self.stamps = StampGuard(self, self.warnings)
        self._pub = self.create_publisher(topics.CMD_VEL.message_class(), topics.CMD_VEL.name,
                                          topics.CMD_VEL.qos_profile())
        from sensorimotor_common.diagnostics import NodeDiagnostics
        self.diagnostics = NodeDiagnostics(
            self, update=lambda: self.diagnostics.set_value('commands', self.commands))
        self.create_subscription(topics.WORLD_INFO.message_class(), topics.WORLD_INFO.name,
                                 guarded(self.warnings, topics.WORLD_INFO.name,
                                         self._on_world_info), topics.WORLD_INFO.qos_profile())
        self._frames = {'color': {}, 'depth': {}}     # stamp ns -> array (a few kept)
        self._waiting = None          # (ns, t, pose) answered once both frames are in
        if self.params['operator'] == 'perception':
            for key, topic in (('color', topics.COLOR_IMAGE), ('depth', topics.DEPTH_IMAGE)):
                self.create_subscription(
                    topic.message_class(), topic.name,
                    guarded(self.warnings, topic.name,
                            lambda msg, key=key: self._on_frame(key, msg)),
                    topic.qos_profile())
        self.create_subscription(topics.GROUND_TRUTH_POSE.message_class(),
                                 topics.GROUND_TRUTH_POSE.name,
                                 guarded(self.warnings, topics.GROUND_TRUTH_POSE.name,
                                         self._on_pose),
                                 topics.GROUND_TRUTH_POSE.qos_profile())
        # Wall-clock retry of a held first pose: in lockstep sim time stands still until the
        # first command arrives, so a sim-time timer would never fire.
        self._first = FirstInputHold(self, self._pub, self.params['wait_for_command_subscribers'],
                                     self._on_pose, 'command', WARN_PERIOD)
        self._hold_timer = self.create_timer(0.05, self._first.release,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'corridor_demonstrator ready: seed {self.params["seed"]}, sample period '
            f'{self.params["sample_period"]:g} s, waiting for {topics.WORLD_INFO.name}')

    def _on_world_info(self, msg):
        """Build the demonstrator for the loaded world (once)."""
        if self._demo is not None:
            return
        from sensorimotor_common.world_info import to_description
        from sim_bridge.corridor_demonstrator import CorridorDemonstrator, CorridorOperator
        try:
            description = to_description(msg)
        except (ValueError, TypeError, AttributeError, KeyError, IndexError) as exc:
            self.warnings.warn('world_info', f'World info cannot be read ({exc}); still '
                               'waiting.')
            return
        try:
            if self.params['operator'] == 'perception':
                self._demo = CorridorOperator(description)
            else:
                self._demo = CorridorDemonstrator(description, seed=self.params['seed'])
        except (ValueError, KeyError, TypeError) as exc:
            self.get_logger().error(f'Cannot drive this world: {exc}',
                                    throttle_duration_sec=WARN_PERIOD)
            return
        name = description.get('world', description.get('name', '?'))
        self.get_logger().info(f'Driving world {name!r}.')
        if self._pending is not None:
            pending, self._pending = self._pending, None
            self._on_pose(pending)

    def _on_pose(self, msg):
        """Answer a pose whose stamp is at least one sample period after the last answer."""
        self.diagnostics.received('pose')
        if self._demo is None:
            self._pending = msg
            return
        if self.commands == 0 and self._first.hold(msg):
            return                # a reliable command sent now would miss the late subscriber
        pose_fields = check_record(msg, POSE_FIELDS)     # BadField: dropped with a warning
        ns = pose_fields['header.stamp']
        if not self.stamps.check('pose', ns, monotonic=False):
            return
        period_ns = int(round(self.params['sample_period'] * 1e9))
        if self._last_ns is not None and ns - self._last_ns < period_ns - 1000:
            return  # a repeat, or not yet time to sample
        self._last_ns = ns
        t = ns * 1e-9
        p, q = msg.pose.position, msg.pose.orientation
        pose = (p.x, p.y, quaternion_to_yaw(q.x, q.y, q.z, q.w))
        if self._stop_sent and self.params['exit_when_finished']:
            # the stop command has been applied (this observation came after it): leave
            self.done = True
            return
        if not self.finished and self._demo.demonstration_finished(pose, t):
            self.finished = True
            self.get_logger().info(
                f'Demonstration finished at t = {t:.1f} s, pose ({pose[0]:.3f}, {pose[1]:.3f}, '
                f'{pose[2]:.3f}); sending stop.')
        if self.finished:
            linear, angular = 0.0, 0.0
            self._stop_sent = True
        elif self.params['operator'] == 'perception':
            self._waiting = (ns, t, pose)
            self._answer_frames()
            return
        else:
            command = self._demo.command(pose, t)
            linear, angular = float(command.linear), float(command.angular)
        self._publish(linear, angular, t)

    def _on_frame(self, key: str, msg):
        """Keep a colour or depth frame by stamp; answer a waiting pose once both are in."""
        from sensorimotor_common.conversions import image_to_array
        ns = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        frame = image_to_array(msg)      # ValueError (bad encoding/size): dropped, warned
        if key == 'color':
            if msg.encoding == 'bgr8':
                frame = frame[..., ::-1]
            elif msg.encoding != 'rgb8':
                raise ValueError(f'colour encoding {msg.encoding!r}, expected rgb8 or bgr8')
        elif frame.ndim != 2:
            raise ValueError(f'depth image must have one channel, got shape {frame.shape}')
        kept = self._frames[key]
        kept[ns] = np.array(frame)
        for old in sorted(kept)[:-FRAMES_KEPT]:
            del kept[old]
        self._answer_frames()

    def _answer_frames(self):
        """The operator's command for the waiting pose, once its colour and depth are in."""
        if self._waiting is None:
            return
        ns, t, pose = self._waiting
        color, depth = self._frames['color'].get(ns), self._frames['depth'].get(ns)
        if color is None or depth is None:
            return
        self._waiting = None
        from sensorimotor_common.rgbd import landmark_bearing, roi_min_depth
        try:
            d = roi_min_depth(depth)
            b = landmark_bearing(color, depth)
        except ValueError as exc:
            self.warnings.warn('frames', f'Frames at {t:.3f} s cannot be read ({exc}): the '
                               'operator reads no depth and no landmark.')
            d, b = float('nan'), float('nan')
        if self._demo.demonstration_finished():
            self.finished = True
            self.get_logger().info(
                f'Demonstration finished at t = {t:.1f} s, pose ({pose[0]:.3f}, {pose[1]:.3f}, '
                f'{pose[2]:.3f}); sending stop.')
            self._stop_sent = True
            self._publish(0.0, 0.0, t)
            return
        command = self._demo.command(t, d, b)
        self._publish(float(command.linear), float(command.angular), t)

    def _publish(self, linear: float, angular: float, t: float):
        msg = topics.CMD_VEL.message_class()()
        msg.linear.x, msg.angular.z = linear, angular
        self._pub.publish(msg)
        self.commands += 1
        label = getattr(self._demo, 'behaviour', None)
        behaviour = label if isinstance(label, str) and label else behaviour_of(linear, angular)
        if behaviour != self._behaviour:
            self.get_logger().info(f'Behaviour at t = {t:.1f} s: {behaviour} '
                                   f'({linear:.3f} m/s, {angular:.3f} rad/s).')
            self._behaviour = behaviour


@entry_point(NODE_NAME, ros=True)
def main(args=None):
    """Entry point: ``corridor_demonstrator --ros-args -p use_sim_time:=true -p seed:=0``."""
    return run_until_done(
        CorridorDemonstratorNode, NODE_NAME,
        lambda node: f'corridor_demonstrator done after {node.commands} commands.', args=args)


if __name__ == '__main__':
    sys.exit(main())
