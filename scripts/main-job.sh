#!/usr/bin/env bash
# The main job on the bundled default case: simulate the scaled-down draw-down test, measure its angles, and
# draw the calibration overlap plots from the checked-in results table. Outputs go to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
# Up to 4 s of flow: the run ends once the discharge has ended and the heap is at rest (docs/case-file.md,
# "End of the run"), after about 2.2 s; the bundled case's own 0.8 s keeps the tests short.
build/dem-run data/cases/small.toml --set time.flow_time_s=4 --out out/small.h5
if [[ -x build/dem-angles ]]; then
  build/dem-angles out/small.h5 --annotate out/small_angles.png --csv out/small_angles.csv
fi
if [[ -x build/dem-iso && -f data/sweeps/small_results.csv ]]; then
  build/dem-iso data/sweeps/small_results.csv data/sweeps/small_measurements.toml --out out/iso
fi
echo "main job done: out/small.h5, out/small_angles.png, out/iso/"
