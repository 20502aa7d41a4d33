"""Frames from received TFMessages, composed the way a tf2 buffer does (for the node tests)."""
import numpy as np


def _matrix(t):
    """4x4 homogeneous matrix of a geometry_msgs/Transform."""
    x, y, z, w = t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w
    m = np.eye(4)
    m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    m[:3, 3] = [t.translation.x, t.translation.y, t.translation.z]
    return m


def frame_in(root, frame, transforms):
    """4x4 pose of ``frame`` in ``root`` through a list of TransformStamped (each child once);
    KeyError when ``frame`` does not reach ``root``."""
    by_child = {t.child_frame_id: t for t in transforms}
    pose = np.eye(4)
    while frame != root:
        t = by_child[frame]
        pose = _matrix(t.transform) @ pose
        frame = t.header.frame_id
    return pose


def frame_ids(messages):
    """Every parent and child frame named in a list of TFMessages."""
    return {f for m in messages for t in m.transforms for f in (t.header.frame_id,
                                                                 t.child_frame_id)}
