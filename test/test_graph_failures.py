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
