"""Parameter files of the graph (ROS 2 YAML), read without ROS.

One file may hold the twin's model parameters only (``config/twin_default.yaml``) or sections
for every node (``config/graph.yaml`` style, where the ``twin`` section also carries the node's
own settings such as ``input`` or ``block_size``). :func:`twin_params_from_file` reads the model
parameters from either, so ``seat-twin simulate --params`` and ``seat-twin launch --params``
accept the same files as the ``twin`` node.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

#: the twin node's own (non-model) parameters, see :mod:`seat_twin.nodes.twin`
TWIN_NODE_SETTINGS = ('input', 'input_channel', 'sample_rate_hz', 'block_size',
                      'block_timeout_s', 'nan_policy', 'gap_factor', 'restart_s',
                      'reset_on_restart', 'frame_id', 'diagnostics_period_s', 'publish_samples',
                      'use_sim_time')


def twin_params_from_file(path: str | Path, **overrides: Any):
    """:class:`~seat_twin.model.params.TwinParams` from the ``twin`` section (or ``/**``) of a
    ROS 2 parameters file, ignoring the node settings; flat-name overrides win."""
    from seat_twin.model.params import params_from_file

    return params_from_file(path, 'twin', ignore=TWIN_NODE_SETTINGS, **overrides)


__all__ = ['TWIN_NODE_SETTINGS', 'twin_params_from_file']
