#!/usr/bin/env bash
# Installs what is needed, then starts the dashboard with the bundled demo maps and
# recordings on http://127.0.0.1:8000 (PDR_PORT to change it). The operator token is
# PDR_OPERATOR_TOKEN, or one the server generates and prints. Data goes to ./.pdr-data.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
exec .venv/bin/pdr serve --host "${PDR_HOST:-127.0.0.1}" --port "${PDR_PORT:-8000}" \
  --data "${PDR_DATA_DIR:-.pdr-data}" "$@"
