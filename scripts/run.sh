#!/usr/bin/env bash
# Runs ThrottleLab against a simulated unit.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
exec throttlelab sim demo "$@"
