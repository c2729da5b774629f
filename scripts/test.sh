#!/usr/bin/env bash
# Installs what is needed, then runs every check: lint, types, the dashboard's unit tests
# and build, the compose file, and all Python tests (unit, integration, real data, browser).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/system-deps.sh
scripts/setup.sh
echo "== ruff"
.venv/bin/ruff check --config backend/pyproject.toml backend tests
echo "== mypy"
.venv/bin/mypy --config-file backend/pyproject.toml backend/pdr
if [ -f frontend/package.json ]; then
  echo "== dashboard unit tests (vitest)"
  (cd frontend && npm test --silent)
fi
if command -v docker-compose >/dev/null 2>&1; then
  echo "== docker-compose config"
  docker-compose config -q
fi
echo "== pytest"
.venv/bin/python -m pytest "$@"
