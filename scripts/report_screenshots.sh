#!/usr/bin/env bash
# Regenerates the README's report screenshots, docs/report_{paper,plan,bench}.png: runs the
# browser test of report.html (tests/studies/report_browser_test.py, headless Chromium) on the
# built `magmas` and keeps one screenshot of each kind of report.
#   bash scripts/report_screenshots.sh [BUILD_DIR]   (default build/; build the `magmas` target first)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
exec /usr/bin/python3 "$root/tests/studies/report_browser_test.py" --magmas "$build/experiments/magmas" \
  --source "$root" --out "$build/tests/studies/report_browser" --docs "$root/docs"
