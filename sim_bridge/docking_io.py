"""NAO docking world <-> ROS messages: the only place where docking data meets message types.

``observation_messages`` turns one :class:`~sim_bridge.worlds.docking.DockingObservation` into
the (topic, message) pairs the bridge publishes, clock first; ``command_from_message`` turns a
``geometry_msgs/Twist`` on ``/cmd_vel`` (plus the latched ``/nao/grasp`` Bool) into a
:class:`~sim_bridge.worlds.docking.WalkCommand`.

Walk command mapping (seed 001 section 4.1: direction, speed, torso orientation change per step;
one step of Delta D = 30 mm per control period of 0.3 s)::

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
import json
import math

from sensorimotor_common import topics
from sensorimotor_common.conversions import array_to_image, ns_to_stamp, yaw_to_quaternion
from sim_bridge.corridor_io import camera_info, time_to_ns, world_info  # noqa: F401 (re-export)

# The docking graph's topics, in publish order (the clock goes first).
PUBLISHED_TOPICS = (topics.CLOCK, topics.HEAD_IMAGE, topics.HEAD_CAMERA_INFO,
                    topics.GROUND_TRUTH_POSE, topics.DOCKING_STATE, topics.WORLD_INFO)
COMMAND_TOPIC = topics.CMD_VEL
GRASP_TOPIC = topics.GRASP
POSE_TOPIC = topics.GROUND_TRUTH_POSE
WORLD_INFO_TOPIC = topics.WORLD_INFO
# bridge parameters handed to the DockingWorld constructor (see world_arguments)
WORLD_PARAMETERS = ('latency', 'camera_share', 'command_share')


@dataclass(frozen=True)
class Frames:
    """Frame ids stamped on the docking messages."""

    world: str = 'world'
    camera: str = 'head_camera_optical_frame'


@dataclass(frozen=True)
class Camera:
    """Head-camera intrinsics in px as the world describes them (for CameraInfo)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float


def world_arguments(params: dict) -> dict:
    """Bridge parameters -> DockingWorld keyword arguments (latency and its split).

    ``command_share`` < 0 means "the rest of the cycle" (``1 - camera_share``, the world's None).
    """
    share = params.get('command_share', -1.0)
    return {'latency': params.get('latency', 'none'),
            'camera_share': float(params.get('camera_share', 0.5)),
            'command_share': None if share is None or share < 0 else float(share)}


def message_arguments(description: dict) -> tuple:
    """Extra arguments of :func:`observation_messages` for a world description."""
    k = description['camera']
    return (Frames(), Camera(int(k['width']), int(k['height']), float(k['fx']), float(k['fy']),
                             float(k['cx']), float(k['cy'])))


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
    from geometry_msgs.msg import PoseStamped
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.world
    x, y, yaw = (float(v) for v in obs.pose)
    msg.pose.position.x, msg.pose.position.y = x, y
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = yaw_to_quaternion(yaw)
    return msg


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


def observation_messages(obs, frames: Frames = Frames(), camera: Camera | None = None):
    """One observation -> list of (Topic, message): clock, head image + info, pose, state.

    The image and its camera info are included only when the observation carries a frame
    (``obs.image`` is not None) and are stamped with ``obs.image_time``; everything else with
    ``obs.time``.
    """
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String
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
    out.append((topics.GROUND_TRUTH_POSE, ground_truth_pose(obs, stamp, frames)))
    out.append((topics.DOCKING_STATE, String(data=json.dumps(state_dict(obs),
                                                             allow_nan=False))))
    return out
