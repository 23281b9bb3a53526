#!/usr/bin/env bash
# The one install script: Debian packages (when missing), the virtual environment, the project.
# Used by `make run`, `make test` and docker/Dockerfile alike.
# Usage: scripts/install.sh [--dev]      (--dev adds test tools and Chromium for browser tests)
set -euo pipefail
cd "$(dirname "$0")/.."
dev=0
[ "${1:-}" = "--dev" ] && dev=1
VENV=${NBRDF_VENV:-.venv}
PYTHON=${PYTHON:-python3}

if [ "$dev" = 1 ]; then bash scripts/install_system_deps.sh --dev; else bash scripts/install_system_deps.sh; fi

stamp="$VENV/.installed-$dev"
if [ -f "$stamp" ] && [ "$stamp" -nt pyproject.toml ] && [ "$stamp" -nt constraints.txt ]; then
  exit 0
fi
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --upgrade pip
# constraints.txt pins every package to the version the published results were measured with
if [ "$dev" = 1 ]; then
  "$VENV/bin/python" -m pip install -q -c constraints.txt -e '.[dev]'
else
  "$VENV/bin/python" -m pip install -q -c constraints.txt -e .
fi
touch "$stamp"
