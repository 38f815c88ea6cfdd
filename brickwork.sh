#!/usr/bin/env bash
# Run brickwork from a fresh checkout: installs what it needs into .venv first.
#   ./brickwork.sh build            # builds the built-in default shell into out/
#   ./brickwork.sh check out/semi-enclosed-shell
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bash "$here/scripts/ensure-venv.sh"
exec "$here/.venv/bin/brickwork" "$@"
