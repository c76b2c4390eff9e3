#!/usr/bin/env bash
# Keeps the README's scene example true: the ```ini block of README.md is examples/quickstart.ini
# byte for byte, and the runner renders it (frames, refinement maps and the statistics CSV).
# Usage: tests/check_readme_scene.sh BUILD_DIR
set -eu
B=${1:-build}
awk '/^```ini$/ { f = 1; next } /^```$/ { if (f) exit } f' README.md > "$B/readme_quickstart.ini"
if ! diff -u examples/quickstart.ini "$B/readme_quickstart.ini"; then
  echo "README.md's scene differs from examples/quickstart.ini: copy the file into the README"; exit 1
fi
rm -rf "$B/quickstart"
"$B/ash_run" examples/quickstart.ini --out "$B/quickstart" --quiet
for f in quickstart_shaded_0060.png quickstart_map_0060.png quickstart_stats.csv; do
  test -s "$B/quickstart/$f" || { echo "ash_run did not write $f"; exit 1; }
done
rows=$(($(wc -l < "$B/quickstart/quickstart_stats.csv") - 1))
[ "$rows" -ge 60 ] || { echo "the statistics CSV has $rows rows, expected one per step (60)"; exit 1; }
