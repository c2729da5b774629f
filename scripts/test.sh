#!/usr/bin/env bash
# Installs what is needed, then runs every check: lint, types, and all tests.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
echo "== ruff"
.venv/bin/ruff check --config backend/pyproject.toml backend tests
echo "== mypy"
.venv/bin/mypy --config-file backend/pyproject.toml backend/pdr
echo "== pytest"
.venv/bin/python -m pytest "$@"
