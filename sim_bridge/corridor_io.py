"""Corridor world <-> ROS messages: the only place where corridor data meets message types.

``observation_messages`` turns one :class:`~sim_bridge.worlds.corridor.CorridorObservation` into
the (topic, message) pairs the bridge publishes, clock first; ``twist_to_command`` turns a
``geometry_msgs/Twist`` into a :class:`~sim_bridge.worlds.corridor.BaseCommand`.  Frames follow
REP 105 / REP 103: ``odom -> base_footprint``, optical frames z forward, x right, y down.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from sensorimotor_common import topics, world_info as world_info_msg
from sensorimotor_common.conversions import (array_to_image, finite_twist, ns_to_stamp,
                                             planar_pose_stamped, yaw_to_quaternion)

# The corridor graph's sensor topics, in publish order (the clock goes first).
FAST_TOPICS = (topics.CLOCK, topics.ODOM, topics.TF, topics.IMU, topics.GROUND_TRUTH_POSE)
CAMERA_TOPICS = (topics.COLOR_IMAGE, topics.COLOR_INFO, topics.DEPTH_IMAGE, topics.DEPTH_INFO,
                 topics.GROUND_TRUTH_CATEGORY)
STATIC_TOPICS = (topics.TF_STATIC, topics.ROBOT_DESCRIPTION)
PUBLISHED_TOPICS = FAST_TOPICS + CAMERA_TOPICS + (topics.WORLD_INFO,) + STATIC_TOPICS
COMMAND_TOPIC = topics.CMD_VEL
WAITED_TOPICS = (topics.GROUND_TRUTH_POSE,)      # what wait_for_subscribers counts
WORLD_INFO_TOPIC = topics.WORLD_INFO


@dataclass(frozen=True)
class Frames:
    """Frame ids stamped on the corridor messages."""

    world: str = 'world'
    odom: str = 'odom'
    base: str = 'base_footprint'
    base_link: str = 'base_link'       # the URDF's root link, on the floor below the base centre
    camera_link: str = 'camera_link'   # the URDF's camera link (x forward, z up)
    imu: str = 'imu_link'
    # depth is registered to the colour image, so both share the colour optical frame
    color: str = 'camera_color_optical_frame'
    depth: str = 'camera_color_optical_frame'


@dataclass(frozen=True)
class Covariances:
    """Diagonal variances put on the wire (SI units squared): odometry pose/twist, gyro."""

    pose_xy: float = 1e-3
    pose_yaw: float = 3e-3
    twist_v: float = 1e-3
    twist_w: float = 3e-3
    gyro: float = 1e-4

    @classmethod
    def from_description(cls, description: dict) -> 'Covariances':
        """Variances from the world's ``describe()`` noise figures (std devs), where present."""
        noise = description.get('noise', {}) if isinstance(description, dict) else {}
        kw = {}
        for key, name in (('odom_xy_std', 'pose_xy'), ('odom_yaw_std', 'pose_yaw'),
                          ('odom_v_std', 'twist_v'), ('odom_w_std', 'twist_w'),
                          ('gyro_std', 'gyro')):
            std = noise.get(key)
            if isinstance(std, (int, float)) and std > 0:
                kw[name] = float(std) ** 2
        return cls(**kw)


def time_to_ns(t: float) -> int:
    """Sim time in seconds -> integer nanoseconds (rounded, so 0.1 s steps stay exact)."""
    return int(round(float(t) * 1e9))


def world_arguments(params: dict) -> dict:
    """Bridge parameters -> CorridorWorld keyword arguments (start and layout variation;
    degrees to radians)."""
    return {'start_jitter': (float(params.get('start_jitter', 0.03)),
                             math.radians(float(params.get('start_yaw_jitter', 2.0)))),
            'layout_jitter': float(params.get('layout_jitter', 0.0)),
            'chair_turn': math.radians(float(params.get('chair_turn', 20.0)))}


def message_arguments(description: dict) -> tuple:
    """Extra arguments of :func:`observation_messages` for a world description."""
    return (Frames(), Covariances.from_description(description))


def twist_to_command(msg):
    """geometry_msgs/Twist -> BaseCommand(linear.x m/s, angular.z rad/s); None if not finite."""
    from sim_bridge.worlds.corridor import BaseCommand
    values = finite_twist(msg)
    if values is None:
        return None
    return BaseCommand(linear=values[0], angular=values[1])


command_from_message = twist_to_command


def zero_command():
    """The stop command."""
    from sim_bridge.worlds.corridor import BaseCommand
    return BaseCommand(linear=0.0, angular=0.0)


def is_zero(command) -> bool:
    """True for the stop command."""
    return command.linear == 0.0 and command.angular == 0.0


def was_clamped(requested, applied, tol: float = 1e-9) -> bool:
    """True when the world applied something other than what was asked (its limits)."""
    return (abs(requested.linear - applied.linear) > tol
            or abs(requested.angular - applied.angular) > tol)


def describe_command(command) -> str:
    """'(0.300 m/s, -0.100 rad/s)' for log sentences."""
    return f'({command.linear:.3f} m/s, {command.angular:.3f} rad/s)'


def camera_info(camera, stamp, frame_id: str):
    """CameraIntrinsics -> sensor_msgs/CameraInfo (pinhole, no distortion)."""
    from sensor_msgs.msg import CameraInfo
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.width, msg.height = int(camera.width), int(camera.height)
    fx, fy, cx, cy = float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy)
    msg.distortion_model = 'plumb_bob'
    msg.d = [0.0] * 5
    msg.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def _diag6(a: float, b: float, c: float, d: float, e: float, f: float) -> list[float]:
    cov = [0.0] * 36
    for i, v in enumerate((a, b, c, d, e, f)):
        cov[7 * i] = float(v)
    return cov


def odometry(obs, stamp, frames: Frames, cov: Covariances):
    """Noisy wheel odometry -> nav_msgs/Odometry (pose in odom, twist in base_footprint)."""
    from nav_msgs.msg import Odometry
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.odom
    msg.child_frame_id = frames.base
    x, y, yaw = (float(v) for v in obs.odom_pose)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    q = yaw_to_quaternion(yaw)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    # planar robot: z, roll and pitch are known exactly (tiny variance), x, y, yaw are not
    msg.pose.covariance = _diag6(cov.pose_xy, cov.pose_xy, 1e-9, 1e-9, 1e-9, cov.pose_yaw)
    v, w = (float(u) for u in obs.odom_twist)
    msg.twist.twist.linear.x = v
    msg.twist.twist.angular.z = w
    msg.twist.covariance = _diag6(cov.twist_v, 1e-9, 1e-9, 1e-9, 1e-9, cov.twist_w)
    return msg


def imu(obs, stamp, frames: Frames, cov: Covariances):
    """Gyro -> sensor_msgs/Imu (angular velocity only: orientation and acceleration unknown)."""
    from sensor_msgs.msg import Imu
    msg = Imu()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.imu
    msg.orientation_covariance[0] = -1.0          # REP 145: no orientation estimate
    msg.angular_velocity.z = float(obs.gyro_z)
    msg.angular_velocity_covariance[0] = cov.gyro
    msg.angular_velocity_covariance[4] = cov.gyro
    msg.angular_velocity_covariance[8] = cov.gyro
    msg.linear_acceleration_covariance[0] = -1.0  # no accelerometer
    return msg


def ground_truth_pose(obs, stamp, frames: Frames):
    """True base pose -> geometry_msgs/PoseStamped in the world frame."""
    return planar_pose_stamped(*obs.true_pose, stamp, frames.world)


def observation_messages(obs, frames: Frames = Frames(), cov: Covariances = Covariances()):
    """One observation -> list of (Topic, message), clock first, then sensors, ground truth.

    Camera messages (images, camera infos, image category) are included only when the
    observation was rendered (``obs.color`` is not None).
    """
    from rosgraph_msgs.msg import Clock
    stamp = ns_to_stamp(time_to_ns(obs.time))
    odom = odometry(obs, stamp, frames, cov)
    out = [(topics.CLOCK, Clock(clock=stamp)),
           (topics.ODOM, odom),
           (topics.TF, odom_transform(odom)),
           (topics.IMU, imu(obs, stamp, frames, cov)),
           (topics.GROUND_TRUTH_POSE, ground_truth_pose(obs, stamp, frames))]
    if obs.color is not None:
        out.append((topics.COLOR_IMAGE, array_to_image(obs.color, 'rgb8', stamp, frames.color)))
        out.append((topics.COLOR_INFO, camera_info(obs.camera, stamp, frames.color)))
        if obs.depth is not None:
            out.append((topics.DEPTH_IMAGE,
                        array_to_image(obs.depth, '32FC1', stamp, frames.depth)))
            out.append((topics.DEPTH_INFO, camera_info(obs.camera, stamp, frames.depth)))
        out.append((topics.GROUND_TRUTH_CATEGORY, image_category(obs.category, stamp,
                                                                 frames.color)))
    return out


def image_category(label: str, stamp, frame_id: str):
    """Category label -> sensorimotor_interfaces/ImageCategory (number from its constants,
    255 for a label that is not one of them)."""
    from sensorimotor_interfaces.msg import ImageCategory
    msg = ImageCategory(label=str(label))
    msg.category = int(getattr(ImageCategory, 'CATEGORY_' + str(label).upper(),
                               ImageCategory.CATEGORY_UNKNOWN))
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


def odom_transform(odom):
    """/tf of an Odometry: its parent -> child frame at its pose (what a driver broadcasts)."""
    from sim_bridge.robot_description import tf_message, transform
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    return tf_message([transform(odom.header.frame_id, odom.child_frame_id, (p.x, p.y, p.z),
                                 (q.x, q.y, q.z, q.w), odom.header.stamp)])


def static_messages(description: dict, frames: Frames = Frames()) -> list:
    """/tf_static and /robot_description of the corridor robot (the URDF's fixed joints,
    base_footprint = base_link on the floor, the colour optical frame under camera_link, the
    IMU at base_link)."""
    from sim_bridge.robot_description import OPTICAL_QUATERNION, static_messages as build
    extra = [(frames.base, frames.base_link, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
             (frames.camera_link, frames.color, (0.0, 0.0, 0.0), OPTICAL_QUATERNION),
             (frames.base_link, frames.imu, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]
    return build(description['robot']['urdf'], extra)


def world_info(description: dict, bridge: dict):
    """World description plus the bridge's settings -> sensorimotor_interfaces/WorldInfo
    (:mod:`sensorimotor_common.world_info`)."""
    return world_info_msg.to_message(description, bridge)
