"""Image and SDR message conversions (the cv_bridge stand-in): round trips, zero-copy views,
and the errors for malformed messages.  Uses the real message classes (no DDS)."""
import numpy as np
import pytest

from sensorimotor_common.conversions import (array_to_image, image_to_array, msg_to_sdr,
                                             ns_to_stamp, sdr_to_msg)

pytest.importorskip('sensor_msgs.msg')


@pytest.mark.parametrize('encoding,shape,dtype', [('rgb8', (12, 16, 3), np.uint8),
                                                  ('bgr8', (12, 16, 3), np.uint8),
                                                  ('mono8', (12, 16), np.uint8),
                                                  ('32FC1', (12, 16), np.float32),
                                                  ('16UC1', (12, 16), np.uint16)])
def test_image_round_trip_is_exact(encoding, shape, dtype):
    rng = np.random.default_rng(1)
    arr = (rng.random(shape) * 200).astype(dtype)
    msg = array_to_image(arr, encoding, ns_to_stamp(1_500_000_000), 'cam')
    assert (msg.height, msg.width, msg.header.stamp.sec, msg.header.frame_id) == \
        (12, 16, 1, 'cam')
    back = image_to_array(msg, encoding)
    assert back.dtype == dtype and back.shape == shape and np.array_equal(back, arr)


def test_image_array_views_the_message_buffer_read_only():
    msg = array_to_image(np.arange(12 * 16 * 3, dtype=np.uint8).reshape(12, 16, 3) % 251,
                         'rgb8')
    arr = image_to_array(msg)
    # no copy: the array shares the message's buffer, and cannot write into it
    assert np.shares_memory(arr, np.frombuffer(msg.data, np.uint8))
    assert not arr.flags.writeable
    with pytest.raises(ValueError):
        arr[0, 0, 0] = 1
    # bytes data (a bag reader's) work too
    msg2 = array_to_image(np.ones((4, 5), np.float32) * 2.5, '32FC1')
    msg2.data = bytes(msg2.data)
    assert np.all(image_to_array(msg2) == 2.5)


def test_big_endian_depth_is_read_as_such():
    msg = array_to_image(np.zeros((2, 3), np.float32), '32FC1')
    msg.data = np.full((2, 3), 1.25, '>f4').tobytes()
    msg.is_bigendian = 1
    assert np.all(image_to_array(msg) == 1.25)


def test_malformed_images_are_refused():
    msg = array_to_image(np.zeros((4, 5, 3), np.uint8), 'rgb8')
    with pytest.raises(ValueError, match='expected a bgr8'):
        image_to_array(msg, 'bgr8')
    msg.step = 14
    with pytest.raises(ValueError, match='step'):
        image_to_array(msg)
    msg.step = 15
    msg.data = bytes(59)
    with pytest.raises(ValueError, match='60'):
        image_to_array(msg)
    msg.encoding = 'yuv422'
    with pytest.raises(ValueError, match='unsupported'):
        image_to_array(msg)
    with pytest.raises(ValueError, match=r'\(H, W, 3\)'):
        array_to_image(np.zeros((4, 5)), 'rgb8')


def test_sdr_round_trip_and_errors():
    msg = sdr_to_msg(np.array([7, 3, 900, 3]), 1024)
    idx, width = msg_to_sdr(msg)
    assert idx.tolist() == [3, 7, 900] and width == 1024
    with pytest.raises(ValueError, match='indices'):
        sdr_to_msg(np.array([1024]), 1024)
    assert msg.width == 1024 and list(msg.active) == [3, 7, 900]
    msg.active = [5, 3]
    with pytest.raises(ValueError, match='sorted'):
        msg_to_sdr(msg)


def test_sdr_reads_the_older_uint32_multiarray():
    from std_msgs.msg import MultiArrayDimension, UInt32MultiArray
    old = UInt32MultiArray(data=[2, 9])
    old.layout.dim = [MultiArrayDimension(label='bits', size=64, stride=64)]
    idx, width = msg_to_sdr(old)
    assert idx.tolist() == [2, 9] and width == 64
