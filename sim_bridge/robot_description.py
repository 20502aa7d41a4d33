"""TF and the robot description of a simulated robot, as robot_state_publisher would give them.

* ``/robot_description`` (std_msgs/String, latched): the URDF text of the world's robot.
* ``/tf_static`` (tf2_msgs/TFMessage, latched): every fixed joint of the URDF (parent link ->
  child link at the joint origin), plus the frames the bridge stamps that the URDF does not
  name (REP 105 ``base_footprint`` under ``base_link``'s floor point, optical frames z forward,
  x right, y down under their camera link, the IMU).
* ``/tf`` (tf2_msgs/TFMessage): the moving frames of each observation (the corridor's
  ``odom -> base_footprint`` from the odometry it publishes; the docking robot's
  ``world -> torso`` from the simulator's ground truth, as it has no odometry), and the frames
  of the URDF's moving joints at the positions the bridge publishes on ``joint_states``
  (:func:`joint_transforms`: what robot_state_publisher computes from them).

Pure message building: no node, no pybullet.  ``static_transforms`` and ``moving_joints``
parse the URDF with the standard library.
"""
from __future__ import annotations

from dataclasses import dataclass
import functools
import math
from pathlib import Path
import xml.etree.ElementTree as ElementTree

MODEL_DIR = Path(__file__).resolve().parent / 'models'
# camera link (x forward, z up) -> optical frame (z forward, x right, y down): rpy -pi/2, 0, -pi/2
OPTICAL_QUATERNION = (-0.5, 0.5, -0.5, 0.5)


@functools.lru_cache(maxsize=8)
def urdf_text(filename: str) -> str:
    """The URDF of ``sim_bridge/models/<filename>``."""
    path = MODEL_DIR / Path(filename).name
    return path.read_text()


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple:
    """URDF roll, pitch, yaw (rad, fixed axes x, y, z) -> quaternion (x, y, z, w)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def quaternion_multiply(a, b) -> tuple:
    """Hamilton product ``a * b`` of quaternions (x, y, z, w): rotate by ``b``, then ``a``."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def rotate(q, v) -> tuple:
    """Vector ``v`` (3,) rotated by the unit quaternion ``q`` (x, y, z, w)."""
    x, y, z, _ = quaternion_multiply(quaternion_multiply(q, (*v, 0.0)),
                                     (-q[0], -q[1], -q[2], q[3]))
    return (x, y, z)


def _origin(joint) -> tuple:
    origin = joint.find('origin')
    xyz = [float(v) for v in (origin.get('xyz', '0 0 0') if origin is not None
                              else '0 0 0').split()]
    rpy = [float(v) for v in (origin.get('rpy', '0 0 0') if origin is not None
                              else '0 0 0').split()]
    return tuple(xyz), rpy_to_quaternion(*rpy)


@dataclass(frozen=True)
class MovingJoint:
    """A revolute, continuous or prismatic joint of a URDF: ``parent`` -> ``child`` link at
    the joint ``origin`` (xyz m, quaternion), moving about / along the unit ``axis``."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple
    quaternion: tuple
    axis: tuple

    def transform(self, position: float) -> tuple:
        """(xyz m, quaternion) of ``child`` in ``parent`` at ``position`` (rad or m)."""
        if self.kind == 'prismatic':
            shift = rotate(self.quaternion, tuple(a * position for a in self.axis))
            return tuple(o + d for o, d in zip(self.xyz, shift)), self.quaternion
        half = 0.5 * position
        turn = (*(a * math.sin(half) for a in self.axis), math.cos(half))
        return self.xyz, quaternion_multiply(self.quaternion, turn)


@functools.lru_cache(maxsize=8)
def moving_joints(urdf: str) -> tuple:
    """The :class:`MovingJoint` of a URDF text, in document order (fixed and floating joints
    left out)."""
    out = []
    for joint in ElementTree.fromstring(urdf).iter('joint'):
        kind = joint.get('type')
        if kind not in ('revolute', 'continuous', 'prismatic'):
            continue
        axis = joint.find('axis')
        a = [float(v) for v in (axis.get('xyz') if axis is not None else '1 0 0').split()]
        norm = math.sqrt(sum(v * v for v in a))
        if norm == 0.0:
            raise ValueError(f'joint {joint.get("name")!r} has a zero axis')
        xyz, q = _origin(joint)
        out.append(MovingJoint(joint.get('name'), kind, joint.find('parent').get('link'),
                               joint.find('child').get('link'), xyz, q,
                               tuple(v / norm for v in a)))
    return tuple(out)


def joint_transforms(urdf: str, names, positions) -> list:
    """(parent, child, xyz m, quaternion) of the moving joints named in ``names`` at
    ``positions`` (rad or m, the same order, as in a sensor_msgs/JointState); a name the URDF
    does not have is a ValueError."""
    by_name = {j.name: j for j in moving_joints(urdf)}
    out = []
    for name, value in zip(names, positions):
        if name not in by_name:
            raise ValueError(f'joint {name!r} is not a moving joint of the URDF')
        j = by_name[name]
        out.append((j.parent, j.child, *j.transform(float(value))))
    return out


def static_transforms(urdf: str) -> list:
    """(parent, child, (x, y, z) m, (qx, qy, qz, qw)) of every fixed joint of a URDF text."""
    out = []
    for joint in ElementTree.fromstring(urdf).iter('joint'):
        if joint.get('type') != 'fixed':
            continue
        out.append((joint.find('parent').get('link'), joint.find('child').get('link'),
                    *_origin(joint)))
    return out


def transform(parent: str, child: str, xyz=(0.0, 0.0, 0.0), quaternion=(0.0, 0.0, 0.0, 1.0),
              stamp=None):
    """geometry_msgs/TransformStamped of ``child`` in ``parent``."""
    from geometry_msgs.msg import TransformStamped
    t = TransformStamped()
    if stamp is not None:
        t.header.stamp = stamp
    t.header.frame_id, t.child_frame_id = parent, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
        float(v) for v in xyz)
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in quaternion)
    return t


def tf_message(transforms):
    """tf2_msgs/TFMessage of TransformStamped messages."""
    from tf2_msgs.msg import TFMessage
    return TFMessage(transforms=list(transforms))


def joint_states(names, positions, stamp, velocities=(), efforts=()):
    """sensor_msgs/JointState of named joints (rad or m; rad/s or m/s; N m or N), as a driver
    publishes it for robot_state_publisher (no frame id)."""
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = [str(n) for n in names]
    msg.position = [float(v) for v in positions]
    msg.velocity = [float(v) for v in velocities]
    msg.effort = [float(v) for v in efforts]
    return msg


def static_messages(urdf_file: str, extra=(), stamp=None) -> list:
    """[(TF_STATIC topic, TFMessage), (ROBOT_DESCRIPTION topic, String)] for a URDF file of
    ``sim_bridge/models`` plus ``extra`` (parent, child, xyz, quaternion) transforms."""
    from std_msgs.msg import String
    from sensorimotor_common import topics
    text = urdf_text(urdf_file)
    frames = static_transforms(text) + list(extra)
    return [(topics.TF_STATIC, tf_message(transform(p, c, xyz, q, stamp)
                                          for p, c, xyz, q in frames)),
            (topics.ROBOT_DESCRIPTION, String(data=text))]
