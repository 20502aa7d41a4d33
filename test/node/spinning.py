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
