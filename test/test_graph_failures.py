"""The graph fails loudly: a node that cannot start stops the launch with its name and log."""
from __future__ import annotations

import pytest

pytest.importorskip('rclpy')

from graph_helpers import ROOT, seat_twin  # noqa: E402


def test_node_failing_at_start_fails_the_demo_loudly(tmp_path):
    cfg = tmp_path / 'graph.yaml'
    text = (ROOT / 'config' / 'graph.yaml').read_text().replace('input: block', 'input: bogus')
    cfg.write_text(text)
    res = seat_twin('demo', '--config', cfg, '--log-dir', tmp_path / 'logs', timeout=90)
    assert res.returncode == 2, (res.stdout, res.stderr)
    assert 'node twin exited with status 2' in res.stderr
    assert 'input must be one of' in res.stderr          # the twin's own message, from its log
    assert 'SEAT1' not in res.stdout                       # no silent offline fallback


def test_missing_files_rejected_before_anything_starts(tmp_path):
    res = seat_twin('launch', '--bag', tmp_path / 'missing', timeout=60)
    assert res.returncode == 2 and 'does not exist' in res.stderr
    res = seat_twin('demo', '--config', tmp_path / 'missing.yaml', timeout=60)
    assert res.returncode == 2 and 'does not exist' in res.stderr


def test_a_record_too_short_ends_the_launch_with_the_minimum(tmp_path):
    """Issue 14: a 15-sample bag stalled ``launch`` for 66 s; now the twin says it ended."""
    import time

    from graph_helpers import make_bag

    make_bag(tmp_path / 'short', 15 / 500.0)
    t0 = time.monotonic()
    res = seat_twin('launch', '--bag', tmp_path / 'short', '--log-dir', tmp_path / 'logs',
                    '--json', timeout=120)
    took = time.monotonic() - t0
    assert res.returncode == 2, (res.stdout, res.stderr)
    assert 'too short' in res.stderr and 'at least 2 s (1000 samples)' in res.stderr
    assert '15 samples' in res.stderr
    print(f'\n15-sample bag: launch ended in {took:.1f} s (start-up included)')
