"""Fuzz tier: generated malformed input for every node and command-line tool (hypothesis).

Every run draws the same examples (``derandomize``: the seed comes from each test, no example
database), so CI is repeatable; ``HYPOTHESIS_PROFILE=explore`` draws new ones each run and
more of them, for a longer search by hand.  The node harnesses of test/node are reused.
"""
import os
from pathlib import Path
import sys

from hypothesis import HealthCheck, settings
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'node'))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'unit'))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'system'))

_COMMON = dict(deadline=None, database=None, print_blob=True,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                      HealthCheck.function_scoped_fixture])
settings.register_profile('ci', derandomize=True, **_COMMON)
settings.register_profile('explore', derandomize=False, max_examples=500, **_COMMON)
settings.load_profile(os.environ.get('HYPOTHESIS_PROFILE', 'ci'))


@pytest.fixture(scope='module')
def context():
    """One rclpy Context for a module's harness (its examples share one running node)."""
    rclpy = pytest.importorskip('rclpy')
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)
