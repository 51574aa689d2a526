"""Benchmark of ``seat-twin gap``: one diagnosis serially and with its candidates on threads.

A two-effect record (slide friction and a sensor delay) on a drifted rig (stiffness and
damping σ = 0.1, masses ±5 %, acquisition faults), drawn from the validation's truth model
and diagnosed from the nominal parameters, as ``seat-twin gap`` does after reading its bag.
Measured in one process, so the figures compare with each other on a shared machine:

- ``serial_s``: :func:`seat_twin.gap.diagnose.diagnose` with ``threads=1`` (best of
  ``--repeat``, after a warm-up run); ``threaded_s``: the same with ``threads=--threads``;
  ``speedup`` = serial_s / threaded_s (at most the number of cores; 1.34 on 2 cores for
  this 60 s record, about 1.6 for a 10-minute bag, whose simulations are longer).
- ``identical``: whether both give the same diagnosis to the last digit (everything but the
  timing); the benchmark fails if not.
- ``simulations``: stepper runs per diagnosis (fits, refits and held-out predictions).

Writes ``bench/results/gap.json``. Run alone (a few minutes of CPU):
``.venv/bin/python bench/bench_gap.py``.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'bench'))

from _timing import best_of  # noqa: E402


def _without_timing(d) -> str:
    js = d.full_json()
    js.pop('timing_s')
    return json.dumps(js, sort_keys=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=60.0, help='record length [s]')
    ap.add_argument('--rate', type=float, default=250.0, help='record rate [Hz]')
    ap.add_argument('--threads', type=int, default=os.cpu_count() or 1)
    ap.add_argument('--repeat', type=int, default=2, help='runs, best kept')
    ap.add_argument('--seed', type=int, default=3)
    ap.add_argument('--out', default=str(ROOT / 'bench' / 'results' / 'gap.json'))
    args = ap.parse_args(argv)

    from seat_twin.gap.diagnose import diagnose
    from seat_twin.gap.truth import make_trial
    from seat_twin.model.params import TwinParams

    nominal = TwinParams()
    trial = make_trial(np.random.default_rng(args.seed), nominal, args.duration,
                       effects=['slide_friction', 'sensor_delay'], fs_hz=args.rate,
                       randomise=0.1, mass_uncertainty=0.05, imperfections=True)
    runs: dict[int, object] = {}

    def run(threads):
        runs[threads] = diagnose(trial.record, nominal, progress=False, threads=threads)

    run(1)   # warm-up: imports, numba cache, first calls
    serial = best_of(lambda: run(1), args.repeat)
    threaded = best_of(lambda: run(args.threads), args.repeat)
    identical = _without_timing(runs[1]) == _without_timing(runs[args.threads])
    d = runs[args.threads]
    res = {
        'record': {'duration_s': args.duration, 'fs_hz': args.rate, 'seed': args.seed,
                   'effects': ['slide_friction', 'sensor_delay'],
                   'channels': sorted(trial.record.channels)},
        'verdict': d.verdict, 'culprits': d.culprits,
        'simulations': d.timing_s['fit_simulations'],
        'threads': args.threads, 'serial_s': round(serial, 2),
        'threaded_s': round(threaded, 2), 'speedup': round(serial / threaded, 3),
        'identical': identical,
        'cpus': os.cpu_count(), 'python': platform.python_version(),
        'numpy': np.__version__, 'machine': platform.machine(),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2) + '\n')
    print(json.dumps(res, indent=2))
    if not identical:
        print('threaded diagnosis differs from the serial one', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
