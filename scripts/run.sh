#!/usr/bin/env bash
# Runs ThrottleLab: builds the dashboard, then the web server with one simulated unit, SQLite in ./data, demo users,
# on http://127.0.0.1:8000 (REST API at /api, OpenAPI docs at /docs).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
bash scripts/frontend.sh build
exec throttlelab serve --demo --sim-units 1 --host 127.0.0.1 --port 8000 "$@"
