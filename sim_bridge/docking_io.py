"""NAO docking world <-> ROS messages: the only place where docking data meets message types.

``observation_messages`` turns one :class:`~sim_bridge.worlds.docking.DockingObservation` into
the (topic, message) pairs the bridge publishes, clock first; ``command_from_message`` turns a
``geometry_msgs/Twist`` on ``/cmd_vel`` (plus the latched ``/nao/grasp`` Bool) into a
:class:`~sim_bridge.worlds.docking.WalkCommand`.

Walk command mapping (the docking paper's section 4.1: direction, speed, torso orientation change
per step; one step of Delta D = 30 mm per control period of 0.3 s)::

    speed     = hypot(linear.x, linear.y) / 0.1 m/s     fraction of a full step, clamped to [0, 1]
    direction = atan2(linear.y, linear.x)               rad, 0 forward, +pi/2 to the robot's left
    turn      = angular.z * 0.3 s                       rad per step, clamped to [-0.1, 0.1]
    grasp     = the last /nao/grasp Bool received since the previous /cmd_vel

``linear.z``, ``angular.x`` and ``angular.y`` are ignored but must be finite: any NaN/inf makes
the whole command a stop.  A zero Twist (or a grasp) is a halting step.

Frames: poses in ``world`` = the docking world's landmark frame (x out of the shelf, z up, yaw =
pi faces the shelf); the image in ``head_camera_optical_frame`` (z forward, x right, y down).
The head image and its camera info are stamped with the frame's *capture* time
(``image_time``), which under latency lies before the clock of the step that delivers it.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from sensorimotor_common import topics
from sensorimotor_common.conversions import (array_to_image, ns_to_stamp,
                                             planar_pose_stamped, stamp_to_ns)
from sim_bridge.worlds.camera import CameraIntrinsics
from sim_bridge.corridor_io import camera_info, time_to_ns, world_info  # noqa: F401 (re-export)

# The docking graph's topics, in publish order (the clock goes first).
PUBLISHED_TOPICS = (topics.CLOCK, topics.HEAD_IMAGE, topics.HEAD_CAMERA_INFO,
                    topics.GROUND_TRUTH_POSE, topics.JOINT_STATES, topics.TF,
                    topics.DOCKING_STATE, topics.WORLD_INFO, topics.TF_STATIC,
                    topics.ROBOT_DESCRIPTION)
COMMAND_TOPIC = topics.CMD_VEL
GRASP_TOPIC = topics.GRASP
WAITED_TOPICS = (topics.GROUND_TRUTH_POSE,)      # what wait_for_subscribers counts
WORLD_INFO_TOPIC = topics.WORLD_INFO
URDF_FILE = 'nao_standin.urdf'                # sim_bridge/models; the world names it too
# bridge parameters handed to the DockingWorld constructor (see world_arguments)
WORLD_PARAMETERS = ('latency', 'camera_share', 'command_share')


@dataclass(frozen=True)
class Frames:
    """Frame ids stamped on the docking messages."""

    world: str = 'world'
    torso: str = 'torso'                     # the URDF's root link
    camera_link: str = 'head_camera_link'    # the URDF's camera link (x forward, z up)
    camera: str = 'head_camera_optical_frame'


def world_arguments(params: dict) -> dict:
    """Bridge parameters -> DockingWorld keyword arguments (latency and its split).

    ``command_share`` < 0 means "the rest of the cycle" (``1 - camera_share``, the world's None).
    """
    share = params.get('command_share', -1.0)
    return {'latency': params.get('latency', 'none'),
            'camera_share': float(params.get('camera_share', 0.5)),
            'command_share': None if share is None or share < 0 else float(share)}


def message_arguments(description: dict) -> tuple:
    """Extra arguments of :func:`observation_messages` for a world description: the frames,
    the camera and the robot's URDF file (``sim_bridge/models``)."""
    k = description['camera']
    camera = CameraIntrinsics(int(k['width']), int(k['height']), float(k['fx']), float(k['fy']),
                              float(k['cx']), float(k['cy']))
    return (Frames(), camera, description['robot']['urdf'])


def twist_to_command(msg, grasp: bool = False):
    """geometry_msgs/Twist (+ grasp) -> WalkCommand, unclamped; None if any field is not finite
    or the step mapping overflows (a velocity near the float maximum).

    See the module docstring for the mapping; clamping is the world's (reported as ``adjusted``).
    """
    from sim_bridge.worlds.docking import WalkCommand
    values = (msg.linear.x, msg.linear.y, msg.linear.z,
              msg.angular.x, msg.angular.y, msg.angular.z)
    if not all(math.isfinite(v) for v in values):
        return None
    command = WalkCommand.from_velocity(msg.linear.x, msg.linear.y, msg.angular.z, bool(grasp))
    try:    # finite but huge velocities overflow the step mapping (hypot, turn): no command
        command.checked()
    except ValueError:
        return None
    return command


command_from_message = twist_to_command


def zero_command():
    """The stop command (a halting step, no grasp)."""
    from sim_bridge.worlds.docking import STOP
    return STOP


def is_zero(command) -> bool:
    """True for the stop command (a grasp is not: it times out to a plain stop in realtime)."""
    return command.speed == 0.0 and command.turn == 0.0 and not command.grasp


def was_clamped(requested, applied, tol: float = 1e-9) -> bool:
    """True when the world applied a different speed or turn than asked (its limits).

    Direction is an angle: a wrapped direction is the same walk, so it does not count.
    """
    d = math.remainder(requested.direction - applied.direction, 2.0 * math.pi)
    return (abs(requested.speed - applied.speed) > tol or abs(requested.turn - applied.turn) > tol
            or (applied.speed > 0 and abs(d) > tol))


def describe_command(command) -> str:
    """'(direction 0.785 rad, speed 0.71, turn 0.030 rad, grasp)' for log sentences."""
    text = (f'(direction {command.direction:.3f} rad, speed {command.speed:.2f}, turn '
            f'{command.turn:.3f} rad')
    return text + (', grasp)' if command.grasp else ')')


def ground_truth_pose(obs, stamp, frames: Frames):
    """True torso pose -> geometry_msgs/PoseStamped in the world (landmark) frame."""
    return planar_pose_stamped(*obs.pose, stamp, frames.world)


def torso_transform(pose, frames: Frames = Frames(), joints=None, urdf_file: str = URDF_FILE):
    """/tf world -> torso from the ground-truth pose (the docking robot has no odometry); the
    planar pose at the torso's height above the floor (``TORSO_HEIGHT``); then, given the
    ``joint_states`` message, the frames of the foot chains at its positions (as
    robot_state_publisher computes them from the URDF)."""
    from sim_bridge.robot_description import (joint_transforms, tf_message, transform,
                                              urdf_text)
    from sim_bridge.worlds.docking import TORSO_HEIGHT
    p, q = pose.pose.position, pose.pose.orientation
    out = [transform(frames.world, frames.torso, (p.x, p.y, TORSO_HEIGHT),
                     (q.x, q.y, q.z, q.w), pose.header.stamp)]
    if joints is not None:
        out += [transform(parent, child, xyz, rot, joints.header.stamp)
                for parent, child, xyz, rot in joint_transforms(
                    urdf_text(urdf_file), joints.name, joints.position)]
    return tf_message(out)


def joint_states(obs, stamp):
    """The foot chains' joint values of an observation -> sensor_msgs/JointState (position m
    for the prismatic x and y joints, rad for the yaw joints; no velocity: the walk is
    kinematic)."""
    from sim_bridge.robot_description import joint_states as build
    from sim_bridge.worlds.docking import FOOT_JOINTS, foot_joint_positions
    values = foot_joint_positions(obs.pose, obs.feet)
    return build([n for side in FOOT_JOINTS for n in side],
                 [v for side in values for v in side], stamp)


def static_messages(description: dict, frames: Frames = Frames()) -> list:
    """/tf_static and /robot_description of the NAO stand-in (the URDF's fixed joints, the
    head camera's optical frame under its link, pitched down by the world's fixed head pitch
    ``CAMERA_PITCH``: the link's x axis is level, the optical axis looks down as the rendered
    image does)."""
    from sim_bridge.robot_description import (OPTICAL_QUATERNION, quaternion_multiply,
                                              rpy_to_quaternion, static_messages as build)
    from sim_bridge.worlds.docking import CAMERA_PITCH
    optical = quaternion_multiply(rpy_to_quaternion(0.0, CAMERA_PITCH, 0.0), OPTICAL_QUATERNION)
    return build(description['robot']['urdf'],
                 [(frames.camera_link, frames.camera, (0.0, 0.0, 0.0), optical)])


def _finite_or_none(values):
    return [[float(v) if math.isfinite(v) else None for v in row] for row in values]


def _command_dict(command) -> dict:
    return {'direction': float(command.direction), 'speed': float(command.speed),
            'turn': float(command.turn), 'grasp': bool(command.grasp)}


def state_dict(obs) -> dict:
    """The ground truth of one observation as a JSON-able dict (the DOCKING_STATE payload).

    Keys: ``time`` s of the trial (since its reset) and ``stamp_ns`` (the messages' stamp on
    the graph's clock, which runs on across resets); ``image_time`` s of the trial and
    ``image_stamp_ns`` of the frame's capture (None without a frame); ``trial_start_ns``
    (stamp of the trial's start: time = (stamp_ns - trial_start_ns) / 1e9);
    ``in_stopping_area``, ``grasp_reached``, ``grasp_executed``, ``halted``,
    ``collision`` (bool); ``pose`` [x m, y m, yaw rad]; ``feet`` [[x, y, yaw] left, right];
    ``landmark_px`` [[column, row] x 4] of the frame (None entries behind the camera);
    ``applied`` and ``acting`` commands {direction, speed, turn, grasp}; ``adjusted`` (what the
    world changed in the command); ``command_delay`` s.
    """
    start_ns = time_to_ns(getattr(obs, 'trial_start', 0.0))
    stamp_ns = time_to_ns(obs.time)
    image_ns = None if obs.image_time is None else time_to_ns(obs.image_time)
    return {
        'time': (stamp_ns - start_ns) / 1e9, 'stamp_ns': stamp_ns,
        'image_time': None if image_ns is None else (image_ns - start_ns) / 1e9,
        'image_stamp_ns': image_ns, 'trial_start_ns': start_ns,
        'in_stopping_area': bool(obs.in_stopping_area),
        'grasp_reached': bool(obs.grasp_reached),
        'grasp_executed': bool(obs.grasp_executed),
        'halted': bool(obs.halted), 'collision': bool(obs.collision),
        'pose': [float(v) for v in obs.pose],
        'feet': _finite_or_none(obs.feet),
        'landmark_px': None if obs.landmark_px is None else _finite_or_none(obs.landmark_px),
        'applied': _command_dict(obs.applied), 'acting': _command_dict(obs.acting),
        'adjusted': list(obs.adjusted), 'command_delay': float(obs.command_delay),
    }


NAN = float('nan')
OUTCOMES = ('', 'docked', 'grasp_missed', 'collision', 'time_limit')
"""Outcome names by DockingState OUTCOME_* number ('' = OUTCOME_NONE)."""


def _walk_message(msg, command: dict):
    msg.direction, msg.speed = float(command['direction']), float(command['speed'])
    msg.turn, msg.grasp = float(command['turn']), bool(command['grasp'])
    return msg


def _pose2d(msg, values):
    values = [NAN if v is None else float(v) for v in values]
    msg.x, msg.y, msg.theta = values
    return msg


def state_message(state: dict, frame_id: str = 'world', outcome: str = ''):
    """A :func:`state_dict` -> sensorimotor_interfaces/DockingState (None -> NaN / flags).

    ``outcome`` (one of :data:`OUTCOMES`) is set by whoever ends a trial (demonstrations).
    """
    from sensorimotor_interfaces.msg import DockingState
    msg = DockingState()
    msg.header.stamp = ns_to_stamp(int(state['stamp_ns']))
    msg.header.frame_id = frame_id
    msg.trial_start = ns_to_stamp(int(state['trial_start_ns']))
    msg.time = float(state['time'])
    msg.has_image = state['image_stamp_ns'] is not None
    if msg.has_image:
        msg.image_stamp = ns_to_stamp(int(state['image_stamp_ns']))
        msg.image_time = float(state['image_time'])
    else:
        msg.image_time = NAN
    for key in ('in_stopping_area', 'grasp_reached', 'grasp_executed', 'halted', 'collision'):
        setattr(msg, key, bool(state[key]))
    _pose2d(msg.pose, state['pose'])
    _pose2d(msg.left_foot, state['feet'][0])
    _pose2d(msg.right_foot, state['feet'][1])
    msg.landmark_in_frame = state['landmark_px'] is not None
    if msg.landmark_in_frame:
        msg.landmark_px = [NAN if v is None else float(v)
                           for row in state['landmark_px'] for v in row]
    _walk_message(msg.applied, state['applied'])
    _walk_message(msg.acting, state['acting'])
    msg.adjusted = [str(a) for a in state['adjusted']]
    msg.command_delay = float(state['command_delay'])
    msg.outcome = OUTCOMES.index(outcome)
    return msg


def _none(v: float):
    return None if math.isnan(v) else float(v)


def _walk_dict(msg) -> dict:
    return {'direction': msg.direction, 'speed': msg.speed, 'turn': msg.turn,
            'grasp': bool(msg.grasp)}


def state_from_message(msg) -> dict:
    """sensorimotor_interfaces/DockingState -> the :func:`state_dict` dict (plus
    ``outcome``: '' or a name of :data:`OUTCOMES`)."""
    image_ns = stamp_to_ns(msg.image_stamp) if msg.has_image else None
    px = list(msg.landmark_px)
    return {
        'time': msg.time, 'stamp_ns': stamp_to_ns(msg.header.stamp),
        'image_time': msg.image_time if msg.has_image else None, 'image_stamp_ns': image_ns,
        'trial_start_ns': stamp_to_ns(msg.trial_start),
        'in_stopping_area': bool(msg.in_stopping_area), 'grasp_reached': bool(msg.grasp_reached),
        'grasp_executed': bool(msg.grasp_executed), 'halted': bool(msg.halted),
        'collision': bool(msg.collision),
        'pose': [msg.pose.x, msg.pose.y, msg.pose.theta],
        'feet': [[_none(f.x), _none(f.y), _none(f.theta)] for f in (msg.left_foot,
                                                                   msg.right_foot)],
        'landmark_px': ([[_none(px[i]), _none(px[i + 1])] for i in range(0, len(px), 2)]
                        if msg.landmark_in_frame else None),
        'applied': _walk_dict(msg.applied), 'acting': _walk_dict(msg.acting),
        'adjusted': list(msg.adjusted), 'command_delay': msg.command_delay,
        'outcome': OUTCOMES[msg.outcome] if msg.outcome < len(OUTCOMES) else '',
    }


def observation_messages(obs, frames: Frames = Frames(), camera: CameraIntrinsics | None = None,
                         urdf_file: str = URDF_FILE):
    """One observation -> list of (Topic, message): clock, head image + info, pose, state.

    The image and its camera info are included only when the observation carries a frame
    (``obs.image`` is not None) and are stamped with ``obs.image_time``; everything else with
    ``obs.time``.
    """
    from rosgraph_msgs.msg import Clock
    stamp = ns_to_stamp(time_to_ns(obs.time))
    out = [(topics.CLOCK, Clock(clock=stamp))]
    if obs.image is not None:
        if camera is None:
            h, w = obs.image.shape[:2]
            raise ValueError(f'a {w}x{h} frame needs the camera intrinsics (message_arguments)')
        captured = ns_to_stamp(time_to_ns(obs.image_time))
        out.append((topics.HEAD_IMAGE, array_to_image(obs.image, 'rgb8', captured,
                                                      frames.camera)))
        out.append((topics.HEAD_CAMERA_INFO, camera_info(camera, captured, frames.camera)))
    pose = ground_truth_pose(obs, stamp, frames)
    out.append((topics.GROUND_TRUTH_POSE, pose))
    joints = joint_states(obs, stamp)
    out.append((topics.JOINT_STATES, joints))
    out.append((topics.TF, torso_transform(pose, frames, joints, urdf_file)))
    out.append((topics.DOCKING_STATE, state_message(state_dict(obs), frames.world)))
    return out
