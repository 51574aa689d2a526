"""Sim-to-real gap diagnosis (issue 9): where the twin is wrong, which unmodelled effect
causes it, and how far the gap shrinks once it is added.

ROS-free. Modules:

- :mod:`seat_twin.gap.rig` — rig-bag channel table, reading and input checks;
- :mod:`seat_twin.gap.model` — the twin plus input/output-side augmentations;
- :mod:`seat_twin.gap.where` — the gap map (channel, band, segment, level, sub-system);
- :mod:`seat_twin.gap.library` — the candidate effects and their fits;
- :mod:`seat_twin.gap.signatures` — evidence per effect (research note §2);
- :mod:`seat_twin.gap.diagnose` — the protocol, held-out scoring, bootstrap, verdict;
- :mod:`seat_twin.gap.report` — text summary and figures;
- :mod:`seat_twin.gap.truth` / :mod:`seat_twin.gap.validate` — synthetic trials with a
  withheld effect (the diagnoser never imports them).

Research note: ``/work/shared/research/gap_diagnosis.md`` (GAP-DX protocol).
"""
from seat_twin.gap.library import EFFECTS

__all__ = ['EFFECTS']
