"""Bounded spinning for the node-tier harnesses (each owns ``self.executor``)."""
import time


def recorded(node, watched) -> dict:
    """Subscriptions of ``node`` that keep every message on the ``watched`` topics
    (:class:`sensorimotor_common.topics.Topic`): topic name -> list of messages."""
    got = {t.name: [] for t in watched}
    for t in watched:
        node.create_subscription(t.message_class(), t.name, got[t.name].append, t.qos_profile())
    return got


def publisher(node, topic):
    """``node``'s publisher on ``topic`` (:class:`sensorimotor_common.topics.Topic`), with
    the topic's declared type and QoS."""
    return node.create_publisher(topic.message_class(), topic.name, topic.qos_profile())


class Spinning:
    """Mixin: ``spin_until`` fails the test after ``spin_timeout`` s; ``spin_for`` just spins."""

    spin_timeout = 20.0

    def spin_until(self, predicate, timeout=None):
        deadline = time.monotonic() + (self.spin_timeout if timeout is None else timeout)
        while not predicate():
            assert time.monotonic() < deadline, 'timed out'
            self.executor.spin_once(timeout_sec=0.01)

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def call_service(self, node, srv_type, name, request):
        """Call the service ``name`` from ``node`` and spin until it answers; the response."""
        client = node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(request)
        self.spin_until(future.done)
        return future.result()

    def change_state(self, node_name, transition, timeout=60.0):
        """Ask a managed node for a transition through its ``change_state`` service (called
        from the harness's test node, ``client_node``, by default ``self.node``); True when it
        succeeded."""
        from lifecycle_msgs.srv import ChangeState
        clients = self.__dict__.setdefault('_lifecycle_clients', {})
        if node_name not in clients:
            node = getattr(self, 'client_node', None) or self.node
            clients[node_name] = node.create_client(ChangeState, f'{node_name}/change_state')
        client = clients[node_name]
        self.spin_until(client.service_is_ready)
        request = ChangeState.Request()
        request.transition.label = transition
        future = client.call_async(request)
        self.spin_until(future.done, timeout)
        return future.result().success


class BridgeHarness(Spinning):
    """The sim bridge (``params``: its parameter overrides) and a test node ``node_name`` that
    records every message on the ``watched`` topics in ``self.got[topic name]``; one executor
    spins both.  ``namespace``: the graph's, apart from other tests' nodes."""

    def __init__(self, context, node_name, watched, namespace=None, **params):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter
        from sim_bridge.sim_bridge_node import BridgeNode
        self.bridge = BridgeNode(context=context, namespace=namespace, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.node = rclpy.create_node(node_name, context=context, namespace=namespace)
        self.got = recorded(self.node, watched)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.bridge)
        self.executor.add_node(self.node)

    def close(self):
        self.executor.shutdown()
        self.bridge.destroy_node()
        self.node.destroy_node()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def publisher(self, topic):
        """The test node's publisher on ``topic`` (:class:`sensorimotor_common.topics.Topic`)."""
        return publisher(self.node, topic)
