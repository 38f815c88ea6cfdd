#!/usr/bin/env bash
# Create .venv in the repository and install brickwork with its test tools, once.
# Re-runs pip only when pyproject.toml changed since the last install.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$here/.venv"
py="${PYTHON:-python3}"
if ! command -v "$py" >/dev/null 2>&1; then
  echo "installing python3 with apt-get" >&2
  apt-get update -qq && apt-get install -y -qq python3 python3-venv python3-pip >/dev/null
fi
if [ ! -x "$venv/bin/python" ]; then
  if ! "$py" -m venv "$venv" 2>/dev/null; then
    echo "installing python3-venv with apt-get" >&2
    apt-get update -qq && apt-get install -y -qq python3-venv >/dev/null
    rm -rf "$venv"
    "$py" -m venv "$venv"
  fi
fi
stamp="$venv/.brickwork-installed"
if [ ! -f "$stamp" ] || [ "$here/pyproject.toml" -nt "$stamp" ]; then
  "$venv/bin/python" -m pip install -q --upgrade pip >/dev/null 2>&1 || true
  "$venv/bin/python" -m pip install -q -e "$here[test,dask]" 2>&1 | grep -v -i "warning" || true
  "$venv/bin/python" -c "import brickwork, manifold3d, trimesh, rhino3dm, hypothesis, pytest, lib3mf, distributed" \
    || { echo "brickwork: installing the dependencies failed" >&2; exit 1; }
  touch "$stamp"
fi
