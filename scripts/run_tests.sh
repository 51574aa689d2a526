#!/usr/bin/env bash
# Run the test suite in the project venv. pytest's exit code 5 ("no tests collected") is turned
# into a loud failure: a CI run that tested nothing must not look green.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
"$ROOT/.venv/bin/python" -m pytest "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "run_tests: pytest collected no tests -- treating as a failure" >&2
  exit 1
fi
exit "$rc"
