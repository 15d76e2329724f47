#!/usr/bin/env bash
# Builds nonholo and runs its main job: every built-in paper scenario, with a report
# (report.html with every figure and animation embedded, report.md, results.json, PNG/GIF)
# written to ${1:-nonholo-report}/.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet maturin
python3 -m pip install --quiet --no-build-isolation -e ".[plot]"
nonholo demo --out "${1:-nonholo-report}"
