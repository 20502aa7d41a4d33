"""Each message type of sensorimotor_interfaces sent from one rclpy node to another over DDS."""
import importlib.util
from pathlib import Path

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from sensorimotor_common.topics import qos_profile  # noqa: E402

_spec = importlib.util.spec_from_file_location(
    'interface_examples', Path(__file__).resolve().parents[1] / 'unit' / 'test_interfaces.py')
interface_examples = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(interface_examples)


@pytest.mark.parametrize('msg_type', sorted(interface_examples.examples()))
def test_type_travels_between_two_nodes(context, msg_type):
    msg = interface_examples.examples()[msg_type]
    cls = type(msg)
    topic = 'interfaces_test/' + msg_type.rsplit('/', 1)[1].lower()
    talker = rclpy.create_node('interfaces_talker', context=context)
    listener = rclpy.create_node('interfaces_listener', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(talker)
    executor.add_node(listener)
    received = []
    try:
        pub = talker.create_publisher(cls, topic, qos_profile('reliable'))
        listener.create_subscription(cls, topic, received.append, qos_profile('reliable'))
        deadline = talker.get_clock().now().nanoseconds + 20 * 10 ** 9
        while pub.get_subscription_count() < 1:
            assert talker.get_clock().now().nanoseconds < deadline, 'no subscriber matched'
            executor.spin_once(timeout_sec=0.01)
        pub.publish(msg)
        while not received:
            assert talker.get_clock().now().nanoseconds < deadline, 'nothing received'
            executor.spin_once(timeout_sec=0.01)
        assert interface_examples.same(received[0], msg)
    finally:
        executor.shutdown()
        talker.destroy_node()
        listener.destroy_node()
