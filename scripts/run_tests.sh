#!/usr/bin/env bash
# The test command of the README and of CI: lint (ruff, configured in pyproject.toml) on the whole
# tree, then pytest in the project venv. Both always run; the exit code is non-zero if either
# failed. pytest's exit code 5 ("no tests collected") is turned into a loud failure: a CI run
# that tested nothing must not look green.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
"$ROOT/.venv/bin/ruff" check .
lint=$?
if [ "$lint" -ne 0 ]; then
  echo "run_tests: ruff check found problems (above); running the tests anyway" >&2
fi
"$ROOT/.venv/bin/python" -m pytest "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "run_tests: pytest collected no tests -- treating as a failure" >&2
  rc=1
fi
if [ "$rc" -eq 0 ] && [ "$lint" -ne 0 ]; then
  echo "run_tests: tests passed but lint failed" >&2
  rc=1
fi
exit "$rc"
