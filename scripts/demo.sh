#!/usr/bin/env bash
# Installs what is needed, then analyses a bundled demo walk.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
.venv/bin/pdr analyze recordings/demo-synthetic-walk.csv "$@"
