"""Test-session isolation for ROS 2.

Every pytest run takes its own ``ROS_DOMAIN_ID`` (held by an exclusive lock file, so parallel
runs on one machine never share one) and keeps DDS discovery on localhost. This runs before any
test module imports rclpy, and node subprocesses inherit the environment.
"""
import fcntl
import os
import random
import tempfile

import pytest

_LOCK_HANDLE = None


def _claim_domain_id() -> int:
    global _LOCK_HANDLE
    ids = list(range(1, 101))
    random.Random(os.getpid()).shuffle(ids)
    for dom in ids:
        path = os.path.join(tempfile.gettempdir(), f'seat_twin_ros_domain_{dom}.lock')
        handle = open(path, 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _LOCK_HANDLE = handle  # held until the interpreter exits
        return dom
    raise RuntimeError('no free ROS_DOMAIN_ID in 1..100 (100 test runs at once?)')


os.environ['ROS_DOMAIN_ID'] = str(_claim_domain_id())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_LOCALHOST_ONLY', None)
os.environ.pop('ROS_STATIC_PEERS', None)
os.environ.setdefault('MPLBACKEND', 'Agg')


@pytest.fixture(scope='session')
def ros_domain_id() -> int:
    """The domain this test run owns."""
    return int(os.environ['ROS_DOMAIN_ID'])
