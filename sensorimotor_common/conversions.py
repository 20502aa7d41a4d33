"""ROS messages to numpy arrays and back: the cv_bridge stand-in and the SDR wire format.

Messages stay at the edge: nodes call these, cores see only arrays and floats.
Every function validates its input and raises ``ValueError`` with what was expected.
"""
from __future__ import annotations

import math

import numpy as np

# Image encodings understood here: name -> (dtype, channels)
IMAGE_ENCODINGS = {
    'rgb8': (np.uint8, 3),
    'bgr8': (np.uint8, 3),
    'mono8': (np.uint8, 1),
    '32FC1': (np.float32, 1),
    '16UC1': (np.uint16, 1),
}


def image_to_array(msg, expected_encoding: str | None = None) -> np.ndarray:
    """sensor_msgs/Image -> array of shape (height, width, channels) or (height, width).

    The array views the message buffer (no copy, read-only).  Raises ValueError on an unknown
    or unexpected encoding, or when ``step``/``data`` do not match the stated size.
    """
    if expected_encoding is not None and msg.encoding != expected_encoding:
        raise ValueError(f'expected a {expected_encoding} image, got {msg.encoding!r}')
    if msg.encoding not in IMAGE_ENCODINGS:
        raise ValueError(f'unsupported image encoding {msg.encoding!r}; '
                         f'supported: {sorted(IMAGE_ENCODINGS)}')
    dtype, channels = IMAGE_ENCODINGS[msg.encoding]
    dtype = np.dtype(dtype)
    h, w = int(msg.height), int(msg.width)
    row = w * channels * dtype.itemsize
    if h <= 0 or w <= 0:
        raise ValueError(f'image has no pixels ({w}x{h})')
    if int(msg.step) != row:
        raise ValueError(f'image step {msg.step} does not match {w} px x {channels} x '
                         f'{dtype.itemsize} B = {row}')
    data = msg.data               # array.array('B') from rclpy, or bytes / memoryview
    try:
        buf = np.frombuffer(data, dtype=np.uint8)   # any buffer: a view, no copy
    except (TypeError, ValueError):
        buf = np.frombuffer(bytes(data), dtype=np.uint8)
    if buf.flags.writeable:
        buf = buf.view()
        buf.flags.writeable = False
    if buf.size != h * row:
        raise ValueError(f'image data has {buf.size} bytes, expected {h} x {row} = {h * row}')
    if msg.is_bigendian and dtype.itemsize > 1:
        dtype = dtype.newbyteorder('>')
    arr = buf.view(dtype)
    return arr.reshape(h, w, channels) if channels > 1 else arr.reshape(h, w)


def array_to_image(array: np.ndarray, encoding: str, stamp=None, frame_id: str = ''):
    """Array (H, W, C) or (H, W) -> sensor_msgs/Image with the given encoding."""
    from sensor_msgs.msg import Image
    if encoding not in IMAGE_ENCODINGS:
        raise ValueError(f'unsupported image encoding {encoding!r}')
    dtype, channels = IMAGE_ENCODINGS[encoding]
    arr = np.ascontiguousarray(array, dtype=dtype)
    if channels == 1 and arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if (channels == 1 and arr.ndim != 2) or (channels > 1 and (arr.ndim != 3
                                                                or arr.shape[2] != channels)):
        want = '(H, W)' if channels == 1 else f'(H, W, {channels})'
        raise ValueError(f'{encoding} needs shape {want}, got {array.shape}')
    msg = Image()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(arr.shape[0]), int(arr.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = int(arr.shape[1] * channels * arr.dtype.itemsize)
    msg.data = arr.tobytes()
    return msg


def sdr_to_msg(active: np.ndarray, width: int):
    """Sorted active-bit indices -> std_msgs/UInt32MultiArray (width in ``layout.dim[0].size``)."""
    from std_msgs.msg import MultiArrayDimension, UInt32MultiArray
    idx = np.asarray(active, dtype=np.int64).ravel()
    if width <= 0:
        raise ValueError(f'SDR width must be positive, got {width}')
    if idx.size and (idx.min() < 0 or idx.max() >= width):
        raise ValueError(f'SDR indices must lie in [0, {width}), got [{idx.min()}, {idx.max()}]')
    idx = np.unique(idx).astype(np.uint32)
    msg = UInt32MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='bits', size=int(width), stride=int(width))]
    msg.data = idx.tolist()
    return msg


def msg_to_sdr(msg) -> tuple[np.ndarray, int]:
    """std_msgs/UInt32MultiArray -> (sorted unique int32 active indices, width)."""
    if not msg.layout.dim:
        raise ValueError('SDR message has no layout.dim[0] giving its width')
    width = int(msg.layout.dim[0].size)
    idx = np.asarray(msg.data, dtype=np.int64)
    if width <= 0:
        raise ValueError(f'SDR width must be positive, got {width}')
    if idx.size and (idx.min() < 0 or idx.max() >= width):
        raise ValueError(f'SDR indices must lie in [0, {width}), got [{idx.min()}, {idx.max()}]')
    if idx.size > 1 and np.any(np.diff(idx) <= 0):
        raise ValueError('SDR indices must be sorted and unique')
    return idx.astype(np.int32), width


def finite_twist(msg) -> tuple[float, float] | None:
    """geometry_msgs/Twist -> (linear.x m/s, angular.z rad/s), or None if any field is NaN/inf."""
    values = (msg.linear.x, msg.linear.y, msg.linear.z,
              msg.angular.x, msg.angular.y, msg.angular.z)
    if not all(math.isfinite(v) for v in values):
        return None
    return float(msg.linear.x), float(msg.angular.z)


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int):
    """Integer nanoseconds -> builtin_interfaces/Time."""
    from builtin_interfaces.msg import Time
    ns = int(ns)
    if ns < 0:
        raise ValueError(f'time must be non-negative, got {ns} ns')
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Yaw (rad, about z) -> quaternion (x, y, z, w)."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def quaternion_to_yaw(x: float, y: float, z: float, w: float) -> float:
    """Quaternion (x, y, z, w) -> yaw (rad) in (-pi, pi]."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
