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

from seat_twin.errors import ParameterError

#: the twin node's own (non-model) parameters, see :mod:`seat_twin.nodes.twin`
TWIN_NODE_SETTINGS = ('input', 'input_channel', 'sample_rate_hz', 'block_size',
                      'block_timeout_s', 'nan_policy', 'gap_factor', 'restart_s',
                      'reset_on_restart', 'frame_id', 'diagnostics_period_s', 'publish_samples',
                      'use_sim_time')


def twin_params_from_file(path: str | Path, **overrides: Any):
    """:class:`~seat_twin.model.params.TwinParams` from the ``twin`` section (or ``/**``) of a
    ROS 2 parameters file, ignoring the node settings; flat-name overrides win."""
    import yaml

    from seat_twin.model.params import PARAMETERS, TwinParams, _flatten

    path = Path(path)
    if not path.is_file():
        raise ParameterError(f'parameters file {path} does not exist')
    try:
        doc = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ParameterError(f'parameters file {path}: not valid YAML ({exc})') from None
    if not isinstance(doc, dict):
        raise ParameterError(f'parameters file {path}: expected a mapping of node names')
    flat: dict[str, Any] = {}
    for key, section in doc.items():
        name = str(key).rstrip('/').split('/')[-1]
        if name not in ('twin', '**') or not isinstance(section, dict):
            continue
        ros = section.get('ros__parameters')
        if not isinstance(ros, dict):
            raise ParameterError(f'parameters file {path}: node {key!r} has no ros__parameters')
        flat.update(_flatten(ros))
    for k in TWIN_NODE_SETTINGS:
        flat.pop(k, None)
    unknown = sorted(set(flat) - set(PARAMETERS))
    if unknown:
        raise ParameterError(f'parameters file {path}: unknown parameter name(s) for node '
                             f"'twin': {unknown}")
    flat.update(overrides)
    return TwinParams.from_flat(flat, source=str(path))


__all__ = ['TWIN_NODE_SETTINGS', 'twin_params_from_file']
