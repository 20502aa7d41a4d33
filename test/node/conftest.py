"""Node tier: rclpy in-process, each test with its own Context (init/shutdown can repeat)."""
import pytest

rclpy = pytest.importorskip('rclpy')


@pytest.fixture
def context():
    """A fresh rclpy Context for one test, shut down afterwards."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)
