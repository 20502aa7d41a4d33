"""TF and the robot description of a simulated robot, as robot_state_publisher would give them.

* ``/robot_description`` (std_msgs/String, latched): the URDF text of the world's robot.
* ``/tf_static`` (tf2_msgs/TFMessage, latched): every fixed joint of the URDF (parent link ->
  child link at the joint origin), plus the frames the bridge stamps that the URDF does not
  name (REP 105 ``base_footprint`` under ``base_link``'s floor point, optical frames z forward,
  x right, y down under their camera link, the IMU).
* ``/tf`` (tf2_msgs/TFMessage): the moving frames of each observation (the corridor's
  ``odom -> base_footprint`` from the odometry it publishes; the docking robot's
  ``world -> torso`` from the simulator's ground truth, as it has no odometry).

Pure message building: no node, no pybullet.  ``static_transforms`` parses the URDF with the
standard library.
"""
from __future__ import annotations

import math
from pathlib import Path
import xml.etree.ElementTree as ElementTree

MODEL_DIR = Path(__file__).resolve().parent / 'models'
# camera link (x forward, z up) -> optical frame (z forward, x right, y down): rpy -pi/2, 0, -pi/2
OPTICAL_QUATERNION = (-0.5, 0.5, -0.5, 0.5)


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


def static_transforms(urdf: str) -> list:
    """(parent, child, (x, y, z) m, (qx, qy, qz, qw)) of every fixed joint of a URDF text."""
    out = []
    for joint in ElementTree.fromstring(urdf).iter('joint'):
        if joint.get('type') != 'fixed':
            continue
        origin = joint.find('origin')
        xyz = [float(v) for v in (origin.get('xyz', '0 0 0') if origin is not None
                                  else '0 0 0').split()]
        rpy = [float(v) for v in (origin.get('rpy', '0 0 0') if origin is not None
                                  else '0 0 0').split()]
        out.append((joint.find('parent').get('link'), joint.find('child').get('link'),
                    tuple(xyz), rpy_to_quaternion(*rpy)))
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
