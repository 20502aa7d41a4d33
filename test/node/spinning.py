"""Bounded spinning for the node-tier harnesses (each owns ``self.executor``)."""
import time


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
