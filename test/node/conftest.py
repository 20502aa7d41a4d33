"""Node tier: rclpy in-process, each test with its own Context (init/shutdown can repeat)."""
import gc

import pytest

rclpy = pytest.importorskip('rclpy')


def _destroy_nodes_of(ctx):
    """Destroy the nodes a test left alive in ``ctx``: shutting a Context down leaves its
    nodes' publishers and subscriptions in the DDS graph until the nodes are collected, and a
    later graph in the same domain counts them (a lockstep bridge waits for a muscle command
    publisher that no longer answers)."""
    from rclpy.node import Node
    gc.collect()
    for obj in gc.get_objects():
        if isinstance(obj, Node) and obj.context is ctx:
            try:
                obj.destroy_node()
            except Exception:  # noqa: BLE001 - destroyed already (the test's own close)
                pass


@pytest.fixture
def context():
    """A fresh rclpy Context for one test; its nodes destroyed and it shut down afterwards."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    _destroy_nodes_of(ctx)
    rclpy.shutdown(context=ctx)
