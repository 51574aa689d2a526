"""Test-session isolation for ROS 2.

Every pytest run takes its own ``ROS_DOMAIN_ID`` (held by an exclusive lock file, so parallel
runs on one machine never share one) and keeps DDS discovery on localhost. This runs before any
test module imports rclpy, and node subprocesses inherit the environment.

With ``CI=true`` in the environment every skip is a failure (hooks of ``ci_guard.py``): a
fixture or dependency that is missing in CI must not pass as a skipped test.
"""
import os
import random
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
from ci_guard import pytest_make_collect_report, pytest_runtest_makereport  # noqa: E402,F401
from ros_domain import claim_domain_id  # noqa: E402


def _claim_domain_id() -> int:
    ids = list(range(1, 101))
    random.Random(os.getpid()).shuffle(ids)
    return claim_domain_id(ids)


os.environ['ROS_DOMAIN_ID'] = str(_claim_domain_id())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_LOCALHOST_ONLY', None)
os.environ.pop('ROS_STATIC_PEERS', None)
os.environ.setdefault('MPLBACKEND', 'Agg')


@pytest.fixture(scope='session')
def ros_domain_id() -> int:
    """Return the ROS domain id this test run owns."""
    return int(os.environ['ROS_DOMAIN_ID'])


@pytest.fixture
def ctx(ros_domain_id):
    """Yield an rclpy ``Context`` of its own on this run's domain (in-process node tests)."""
    rclpy = pytest.importorskip('rclpy')
    from rclpy.context import Context

    c = Context()
    rclpy.init(context=c, domain_id=ros_domain_id)
    yield c
    rclpy.try_shutdown(context=c)
