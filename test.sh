#!/usr/bin/env bash
# Run the whole test suite from a fresh checkout: installs what it needs into .venv first.
# Extra arguments go to pytest. pytest's exit code 5 (no tests collected) is a failure.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bash "$here/scripts/ensure-venv.sh" || exit 1
cd "$here"
workers=$(nproc 2>/dev/null || echo 2)
"$here/.venv/bin/python" -m pytest -q -n "$workers" -p no:cacheprovider "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "test.sh: no tests were collected; that is a failure" >&2
  exit 1
fi
exit "$rc"
