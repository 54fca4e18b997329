#!/usr/bin/env bash
# The exit-code table of docs/errors.md, tool by tool: each case provokes one code with a real input and checks the
# exact code and a fragment of the one-line message on stderr.
#   exit_codes.sh TOOL BIN_DIR WORK_DIR FAKE_DEM_RUN
# TOOL: dem-run, dem-import-liggghts, dem-angles, dem-sweep, dem-iso, dem-diagnose or dem-calibrate.
# FAKE_DEM_RUN: the stand-in solver of tests/calib (fake_dem_run.cpp) for the calib tools' runs.
set -u
tool=$1 work=$3
bin=$(cd "$2" && pwd) fake=$(realpath "$4") src=$(cd "$(dirname "$0")/../.." && pwd)
W=$work/$tool
rm -rf "$W"
mkdir -p "$W"
cd "$W" || exit 1
touch plain  # a regular file: "plain/x" cannot be created, even by root
exe=$bin/$tool
n=0 failed=0

# check WANT FRAGMENT RC: the case's exit code is WANT and its stderr (case<n>.err) holds FRAGMENT.
check() {
  local want=$1 fragment=$2 rc=$3 err=$W/case$n.err
  if [ "$rc" != "$want" ]; then
    echo "FAIL case $n ($what): exit $rc, expected $want"; failed=1
  elif [ -n "$fragment" ] && ! grep -qF -- "$fragment" "$err"; then
    echo "FAIL case $n ($what): stderr lacks '$fragment'"; failed=1
  else
    echo "ok   case $n ($what): exit $rc"
    return
  fi
  sed 's/^/     | /' "$err"
}

# expect WANT FRAGMENT WHAT -- ARGS...: runs TOOL ARGS and checks it.
expect() {
  local want=$1 fragment=$2
  what=$3
  shift 4
  n=$((n + 1))
  "$exe" "$@" > "case$n.out" 2> "case$n.err"
  check "$want" "$fragment" $?
}

# expect_full_disk WANT FRAGMENT WHAT KIB -- ARGS...: as expect, with files limited to KIB KiB (a full disk).
expect_full_disk() {
  local want=$1 fragment=$2 kib=$4
  what=$3
  shift 5
  n=$((n + 1))
  (ulimit -f "$kib"; trap '' XFSZ; exec "$exe" "$@") > "case$n.out" 2> "case$n.err"
  check "$want" "$fragment" $?
}

# expect_stopped WANT FRAGMENT WHAT PIDFILE -- ARGS...: starts TOOL ARGS, sends SIGTERM once PIDFILE has a line
# (the solver runs have started) or, with PIDFILE "-", after a second, and checks how it ended.
expect_stopped() {
  local want=$1 fragment=$2 pidfile=$4
  what=$3
  shift 5
  n=$((n + 1))
  "$exe" "$@" > "case$n.out" 2> "case$n.err" &
  local pid=$!
  if [ "$pidfile" = - ]; then
    sleep 1
  else
    for _ in $(seq 300); do [ -s "$pidfile" ] || ! kill -0 "$pid" 2> /dev/null && break; sleep 0.1; done
  fi
  kill -TERM "$pid"
  wait "$pid"
  check "$want" "$fragment" $?
}

# The small case cut to 37 steps (0.1 s).
small=$src/data/cases/small.toml
short=(--threads 1 --quiet --set fill.settle_min_time_s=0 --set fill.settle_max_time_s=0.002
       --set time.flow_time_s=0.0005)

case_dem_run() {
  expect 0 "" "a short run" -- "$small" "${short[@]}" --out ok.h5
  expect 2 "unknown key 'contact.bogus'" "bad key" -- "$small" "${short[@]}" --set contact.bogus=1 --out b.h5
  expect 2 "a case file is required" "no case" -- --quiet
  expect 4 "cannot open case file" "missing case file" -- missing.toml --out b.h5
  expect 4 "plain/u.h5" "unwritable output" -- "$small" "${short[@]}" --out plain/u.h5
  expect 3 "exceeds guards.max_overlap_fraction" "unstable: huge time step" -- "$small" "${short[@]}" \
    --set time.dt_s=0.0005 --set guards.check_interval_steps=2 --set time.flow_time_s=0.01 --out unstable.h5
  grep -q unstable unstable.h5 || { echo "FAIL: the unstable run's run file lacks status \"unstable\""; failed=1; }
  expect_stopped 5 "checkpoint stopped.h5.ckpt written" "SIGTERM" - -- "$small" "${short[@]}" \
    --set time.flow_time_s=5 --out stopped.h5
  [ -s stopped.h5.ckpt ] || { echo "FAIL: no checkpoint after SIGTERM"; failed=1; }
}

case_dem_import_liggghts() {
  printf 'not a dump\n' > bad.dump
  expect 2 "--out needs --dir" "bad options" -- --out x.h5
  expect 2 "bad.dump:1: expected 'ITEM: TIMESTEP'" "malformed dump" -- --dump bad.dump --case "$small" \
    --packing-out p.h5
  expect 4 "missing.dump: cannot open" "missing dump" -- --dump missing.dump --case "$small" --packing-out p.h5
  expect 4 "nodir/case.toml: cannot open case file" "missing deck" -- --dir nodir --out x.h5
}

case_dem_angles() {
  expect 0 "" "synthetic heap" -- synth-heap --out heap.h5
  printf 'not a dump\n' > bad.dump
  expect 2 "fit range = 0.9,0.1" "bad option value" -- heap.h5 --fit-range 0.9,0.1
  expect 2 'depth region "middle" is not one of' "bad depth region" -- heap.h5 --depth-region middle
  expect 0 "" "bulk depth region" -- heap.h5 --depth-region bulk --csv bulk.csv
  expect 2 "bad.dump: unknown input" "unreadable content" -- bad.dump
  expect 4 "missing.h5: no such file" "missing input" -- missing.h5
  expect 4 "plain/a.csv: cannot create" "unwritable output" -- heap.h5 --csv plain/a.csv
  expect 2 "skipped: bad.dump: unknown input" "--keep-going: the worst code of the skipped" -- heap.h5 bad.dump \
    --keep-going
}

design() {
  printf '[contact]\nfriction_pp = 0.5\n' > base.toml
  printf 'base_case = "base.toml"\nopenings = [0.12]\n[[axis]]\nkey = "contact.friction_pp"\nvalues = [0.3, 0.6]\n'\
'[[axis]]\nkey = "contact.rolling_friction"\nvalues = [0.4, 0.9]\n' > design.toml
}

case_dem_sweep() {
  design
  printf 'base_case = "base.toml"\nopenings = [0.12\n' > bad.toml
  expect 4 "missing.toml: cannot open design file" "missing design" -- plan missing.toml --out s0
  expect 2 "bad.toml: line 2" "design syntax" -- plan bad.toml --out s0
  expect 4 "Not a directory" "unwritable sweep folder" -- plan design.toml --out plain/s
  # 900 rows: a manifest of ~100 kB against files of at most 4 KiB (stderr needs one line).
  values=$(seq -s, 0.01 0.01 0.3)
  sed "s/values = \[.*\]/values = [$values]/" design.toml > big.toml
  expect_full_disk 4 "File too large" "full disk" 4 -- plan big.toml --out full
  if [ -e full/manifest.csv ] || [ -e full/design.toml ]; then echo "FAIL: plan on a full disk left files"; failed=1; fi
  expect 0 "" "plan" -- plan design.toml --out s
  expect 2 "--index 9 outside 0..3" "bad index" -- run-one s --index 9 --solver "$fake"
  expect 2 "no manifest" "not a sweep folder" -- collect nosweep
  FAKE_DEM_FAIL_MU_R=0.8 expect 1 "" "a run failed" -- run s --quiet --solver "$fake"
  grep -q "2 failed" "case$n.out" || { echo "FAIL: the summary does not count 2 failed runs"; failed=1; }
  FAKE_DEM_SLEEP_S=60 FAKE_DEM_PIDFILE=$W/pids expect_stopped 5 "stopped by signal 15" "SIGTERM" "$W/pids" -- \
    run s --quiet -P 2 --solver "$fake"
}

case_dem_iso() {
  local results=$src/data/sweeps/small_results.csv meas=$src/data/sweeps/small_measurements.toml
  printf '[[opening]\n' > bad.toml
  expect 0 "" "analysis" -- "$results" "$meas" --out ok --no-plots
  expect 2 "bad.toml: line 1" "measurement syntax" -- "$results" bad.toml --out o
  expect 2 "--connectivity must be 4 or 8" "bad option" -- "$results" "$meas" --connectivity 5 --out o
  expect 4 "missing.csv: cannot open CSV file" "missing results" -- missing.csv "$meas" --out o
  expect 4 "missing.toml: cannot open measurement file" "missing measurements" -- "$results" missing.toml --out o
  expect 4 "Not a directory" "unwritable output" -- "$results" "$meas" --out plain/o
  expect_full_disk 4 "File too large" "full disk" 19 -- "$results" "$meas" --out full
  [ -z "$(ls -A full 2>/dev/null)" ] || { echo "FAIL: a report was left on the full disk"; failed=1; }
}

case_dem_diagnose() {
  local config=$src/data/diagnose/diagnose.toml
  printf 'base_case = [\n' > bad.toml
  expect 4 "missing.toml: cannot open diagnosis file" "missing diagnosis file" -- synth missing.toml --seed 1 \
    --openings 0.05 --out d --solver "$fake"
  expect 2 "bad.toml: line 1" "diagnosis syntax" -- synth bad.toml --seed 1 --openings 0.05 --out d --solver "$fake"
  expect 2 "solver not found" "no solver" -- synth "$config" --seed 1 --openings 0.05 --out d --solver nosolver
  expect 2 "no [[out_of_family]] entry named 'nope' (allowed: wall_friction, cdt_rolling)" "unknown out-of-family" -- \
    synth "$config" --seed 1 --openings 0.05 --out d --solver "$fake" --out-of-family nope
  expect 2 "excludes" "null and out-of-family" -- synth "$config" --seed 1 --openings 0.05 --out d --solver "$fake" \
    --null --out-of-family wall_friction
  expect 4 "missing.toml: cannot open measurement file" "missing measurements" -- run "$config" \
    --measurements missing.toml --base-sweep nosweep --out d --solver "$fake"
  FAKE_DEM_SLEEP_S=60 FAKE_DEM_PIDFILE=$W/pids expect_stopped 5 "stopped by signal 15" "SIGTERM" "$W/pids" -- \
    synth "$config" --seed 1 --openings 0.05 --out stopped --quiet --solver "$fake"
}

case_dem_calibrate() {
  printf '[contact]\nfriction_pp = 0.5\n' > base.toml
  printf '[[opening]]\nslot_width_m = 0.12\nmass_loss_kg = { mean = 1.96 }\n[[opening]]\nslot_width_m = 0.15\n'\
'mass_loss_kg = { mean = 3.35 }\n' > meas.toml
  printf 'base_case = "base.toml"\nmeasurements = "meas.toml"\nseed = 3\n[[parameter]]\n'\
'key = "contact.friction_pp"\nrange = [0.3, 1.0]\n[[parameter]]\nkey = "contact.rolling_friction"\n'\
'range = [0.1, 0.8]\n[waves]\nfirst_points = 4\npoints = 2\nmax = 2\n[stop]\nruns = 40\n' > cal.toml
  sed 's/seed = 3/seed = "x"/' cal.toml > bad.toml
  expect 4 "missing.toml: cannot open calibration file" "missing calibration file" -- plan missing.toml --out c \
    --no-check
  expect 2 "bad.toml: line 3: seed must be an integer" "bad value" -- plan bad.toml --out c --no-check
  expect 4 "nomeas.toml: cannot open measurement file" "missing --measurements" -- plan cal.toml --out c \
    --no-check --measurements nomeas.toml
  expect 2 "not a calibration folder" "not a folder" -- status nofolder
  expect 0 "" "plan" -- plan cal.toml --out c --no-check
  FAKE_DEM_SLEEP_S=60 FAKE_DEM_PIDFILE=$W/pids expect_stopped 5 "stopped by signal 15" "SIGTERM" "$W/pids" -- \
    run c --quiet -P 2 --solver "$fake"
}

case "$tool" in
  dem-run | dem-import-liggghts | dem-angles | dem-sweep | dem-iso | dem-diagnose | dem-calibrate)
    "case_${tool//-/_}" ;;
  *) echo "usage: $0 TOOL BIN_DIR WORK_DIR FAKE_DEM_RUN (TOOL: dem-run ... dem-calibrate)" >&2; exit 2 ;;
esac
[ "$failed" = 0 ] && echo "PASS: $n cases of $tool"
exit "$failed"
