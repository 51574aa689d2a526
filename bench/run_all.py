"""Run every ``bench/bench_*.py`` in turn (``make bench``).

Each benchmark runs in its own interpreter (the one running this script), with its default
arguments, so one failing benchmark does not stop the others; each writes its own
``bench/results/<name>.json``. Exit status: 0 if all succeeded, 1 otherwise.
Run: ``.venv/bin/python bench/run_all.py [name ...]`` (names without ``bench_``/``.py`` select).
"""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    select = set(sys.argv[1:] if argv is None else argv)
    scripts = sorted(HERE.glob('bench_*.py'))
    if select:
        scripts = [s for s in scripts if s.stem.removeprefix('bench_') in select]
    if not scripts:
        print(f'no benchmark matches {sorted(select)} in {HERE}', file=sys.stderr)
        return 1
    failed = []
    for script in scripts:
        print(f'=== {script.name}', flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(script)], cwd=HERE.parent)
        print(f'=== {script.name}: {"ok" if rc == 0 else f"FAILED (exit {rc})"} in '
              f'{time.perf_counter() - t0:.1f} s\n', flush=True)
        if rc != 0:
            failed.append(script.name)
    if failed:
        print(f'failed: {", ".join(failed)}', file=sys.stderr)
        return 1
    print(f'all {len(scripts)} benchmarks ok')
    return 0


if __name__ == '__main__':
    sys.exit(main())
