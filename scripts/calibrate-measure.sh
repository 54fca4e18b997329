#!/usr/bin/env bash
# The measurement campaign of dem-calibrate against grid sweeps (docs/calibrate.md "Measuring it"), resumable, in
# the background. Stage `small` (the default): three known truths on the small rig, for each `dem-calibrate
# target`, `plan`, `run`, `report`; then two grids over the same four parameters, ranges and openings (dem-sweep:
# one of about one calibration's cost, one of about 10x), each run once and judged against every target by the
# band rule; then the comparison table. Stage `paper`: dem-calibrate on the mid rig against the paper's
# measurements (at most 150 runs), the discrepancy loop over its runs (dem-diagnose, GP surrogate), then one
# full-size run of its best point at 120 mm. Each finished step adds a
# provenance row (commit, case, seed, threads, runs, wall time, core-hours) to the steps table, refreshes the
# comparison table and copies the step's report; all of it is committed at once, so a fresh machine loses at most
# the runs in flight. Every tool below resumes from its run files, so a stopped campaign goes on where it was.
#
# Usage: bash scripts/calibrate-measure.sh start [small|paper]   # start or resume in the background
#        bash scripts/calibrate-measure.sh status [small|paper]  # done / in progress / to do, per step
#        bash scripts/calibrate-measure.sh stop                  # stop the campaign and its runs
#        bash scripts/calibrate-measure.sh run [small|paper]     # the same work in the foreground
#        bash scripts/calibrate-measure.sh report                # print the comparison table (markdown)
# Env: MEASURE_DIR (folders of the runs; default out/calibrate-measure), RESULTS_DIR (tables and reports; default
# data/calibrate/results), PROCS (2) runs at a time with THREADS (1) threads each, PAPER_PROCS (1) and
# PAPER_THREADS (2) for stage paper, PAPER_DIAG and PAPER_DIAG_MEAS (its diagnosis and measurement files),
# PAPER_FULL_SCALE (KEY=FACTOR words: the mid rig's best point to the full rig's; default CED and AED x 5/3),
# PAPER_RUN_OPTS (more `dem-calibrate run` options there, e.g. `--slurm
# --submit`), NICE (10), COMMIT_RESULTS (1: git-commit the results after each step),
# TARGETS (the three calibration files), GRID_EQUAL (3,3,3,2) and GRID_10X (5,5,5,4) points per parameter,
# CAL_SET (overrides for every calibration file, `SECTION.KEY=VALUE` words), SOLVER (another dem-run), NO_CHECK
# (1: plan without the solver's check of the case keys, for a solver without `--check`).
# SMOKE=1: tiny budgets for a check of the whole chain (2 openings, 4 points, 10 runs per calibration, grids of
# 2x2x1x1 and 3x2x1x1, one truth seed), in /tmp/calibrate-measure-smoke, nothing committed.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
PY=/usr/bin/python3
HELP="$ROOT/scripts/calibrate-measure.py"
SMOKE=${SMOKE:-0}
if [ "$SMOKE" = 1 ]; then
  MEASURE_DIR=${MEASURE_DIR:-/tmp/calibrate-measure-smoke}
  RESULTS_DIR=${RESULTS_DIR:-$MEASURE_DIR/results}
  COMMIT_RESULTS=${COMMIT_RESULTS:-0}
  GRID_EQUAL=${GRID_EQUAL:-2,2,1,1}
  GRID_10X=${GRID_10X:-3,2,1,1}
  CAL_SET=${CAL_SET:-"observables.openings=[0.048,0.06] waves.first_points=4 waves.points=2 waves.max=2 \
replicates.points=0 truth.seeds=[1001] confirm.seeds=[1] stop.runs=10"}
fi
MEASURE_DIR=${MEASURE_DIR:-$ROOT/out/calibrate-measure}
RESULTS_DIR=${RESULTS_DIR:-$ROOT/data/calibrate/results}
PROCS=${PROCS:-2}
THREADS=${THREADS:-1}
PAPER_PROCS=${PAPER_PROCS:-1}
PAPER_THREADS=${PAPER_THREADS:-2}
PAPER_RUN_OPTS=${PAPER_RUN_OPTS:-}
NICE=${NICE:-10}
COMMIT_RESULTS=${COMMIT_RESULTS:-1}
GRID_EQUAL=${GRID_EQUAL:-3,3,3,2}
GRID_10X=${GRID_10X:-5,5,5,4}
CAL_SET=${CAL_SET:-}
TARGETS=${TARGETS:-"data/calibrate/small_known_truth.toml data/calibrate/small_known_truth_2.toml \
data/calibrate/small_known_truth_3.toml"}
PAPER_CAL=${PAPER_CAL:-data/calibrate/paper_mid.toml}
PAPER_FULL_CASE=${PAPER_FULL_CASE:-data/cases/paper.toml}
PAPER_DIAG=${PAPER_DIAG:-data/diagnose/paper_mid_diagnose.toml}
PAPER_DIAG_MEAS=${PAPER_DIAG_MEAS:-data/paper/measurements_mid_rig.toml}
# The mid rig's CED and AED times s = 5/3 are the full rig's (docs/fidelity.md, "Coarse graining and cohesion").
PAPER_FULL_SCALE=${PAPER_FULL_SCALE:-"contact.ced_j_m3=5/3 walls.aed_j_m3=5/3"}
read -ra TARGET_LIST <<< "$TARGETS"
SOLVER=${SOLVER:-}
NO_CHECK=${NO_CHECK:-0}
verb=${1:-status}
stage=${2:-small}
D=$MEASURE_DIR
PIDFILE=$D/measure.pid
LOG=$D/measure.log
STEPS=$RESULTS_DIR/steps.csv
SUMMARY=$RESULTS_DIR/summary.csv
case "$verb" in start | run | report) mkdir -p "$D" "$RESULTS_DIR" ;; esac

solver_opt=()
[ -n "$SOLVER" ] && solver_opt=(--solver "$SOLVER")
check_opt=()
[ "$NO_CHECK" = 1 ] && check_opt=(--no-check)
log() { if [ -d "$D" ]; then echo "$(date -u +%FT%TZ) $*" >> "$LOG"; fi; }
running() { [ -f "$PIDFILE" ] && kill -0 "$(cat "$PIDFILE")" 2> /dev/null; }
is_done() { [ -f "$STEPS" ] && cut -d, -f1 "$STEPS" | grep -qx "$1"; }
commit_id() { git -C "$ROOT" rev-parse --short HEAD; }

# The calibration file of target t (1-based): the checked-in file, or with CAL_SET a copy with the overrides.
target_cal() {
  local src=${TARGET_LIST[$(( $1 - 1 ))]:-}
  [ -n "$src" ] || { echo "no target $1 in TARGETS" >&2; return 2; }
  case "$src" in /*) ;; *) src=$ROOT/$src ;; esac
  if [ -z "$CAL_SET" ]; then echo "$src"; return; fi
  mkdir -p "$D/configs"
  local out=$D/configs/target$1.toml sets=()
  for kv in $CAL_SET; do sets+=(--set "$kv"); done
  "$PY" "$HELP" derive "$src" "$out.tmp" "${sets[@]}" && mv "$out.tmp" "$out" && echo "$out"
}
n_targets() { echo "${#TARGET_LIST[@]}"; }
rel() { case "$1" in "$ROOT"/*) echo "${1#"$ROOT"/}" ;; *) echo "$1" ;; esac; }

grids_spec() { echo "grid_equal=$D/grid_equal,grid_10x=$D/grid_10x"; }
targets_csv() {
  local t out=""
  for t in $(seq 1 "$(n_targets)"); do out+="${out:+,}$(target_cal "$t")"; done
  echo "$out"
}

refresh_summary() {
  local md=$RESULTS_DIR/summary.md
  "$PY" "$HELP" summary --dir "$D" --targets "$(targets_csv)" --grids "$(grids_spec)" --csv "$SUMMARY" \
    --root "$ROOT" > "$md.tmp" 2>> "$LOG" || { log "warning: the comparison table could not be made"; return 0; }
  mv "$md.tmp" "$md"
}

# record NAME KIND CONFIG CASE SEED THREADS PROCS RESULT FOLDER...: provenance row, table, report copy, commit.
record() {
  local name=$1 kind=$2 config=$3 case=$4 seed=$5 threads=$6 procs=$7 result=$8
  shift 8
  local elapsed header=()
  elapsed=$(awk '{s += $1} END {print s + 0}' "$D/$name.elapsed_s" 2> /dev/null || echo 0)
  [ -f "$STEPS" ] || header=(--header)
  "$PY" "$HELP" step-row "$name" "$kind" "$(rel "$config")" "$(rel "$case")" "$seed" "$threads" "$procs" "$elapsed" \
    "$(commit_id)" "$result" "$@" "${header[@]}" >> "$STEPS"
  local files=("$STEPS")
  if [ -d "$1/report" ]; then  # a calibration's report: markdown, JSON and PNG figures
    rm -rf "${RESULTS_DIR:?}/$name"
    mkdir -p "$RESULTS_DIR/$name"
    cp "$1"/report/report.md "$1"/report/report.json "$RESULTS_DIR/$name/"
    cp "$1"/report/*.png "$RESULTS_DIR/$name/" 2> /dev/null || true
    files+=("$RESULTS_DIR/$name")
  fi
  if [ "$stage" = small ]; then
    refresh_summary
    [ -f "$SUMMARY" ] && files+=("$SUMMARY" "$RESULTS_DIR/summary.md")
  fi
  log "$name: done ($result)"
  if [ "$COMMIT_RESULTS" = 1 ]; then
    local msg="data/calibrate/results: step $name finished (calibrate-measure.sh)"
    { git -C "$ROOT" add -- "${files[@]}" && git -C "$ROOT" commit -q -m "$msg" -- "${files[@]}"; } ||
      log "warning: could not commit the results of $name"
  fi
}

# timed NAME CMD...: runs CMD at nice NICE, output to the log, adding its wall seconds to D/NAME.elapsed_s.
timed() {
  local name=$1 t0 rc=0
  shift
  t0=$(date +%s)
  nice -n "$NICE" "$@" >> "$LOG" 2>&1 || rc=$?
  echo $(( $(date +%s) - t0 )) >> "$D/$name.elapsed_s"
  return $rc
}

cal_info() { "$PY" "$HELP" info "$1" "$2"; }  # CAL truth-seeds|base-case|seed|collect-opts

step_target() {  # t: the truth's runs and synthetic measurements
  local t=$1 cal name=truth$1
  is_done "$name" && return 0
  cal=$(target_cal "$t")
  log "$name: dem-calibrate target $(rel "$cal")"
  timed "$name" "$BUILD/dem-calibrate" target "$cal" --out "$D/$name" -P "$PROCS" -T "$THREADS" --quiet \
    "${solver_opt[@]}" || { log "$name: dem-calibrate target failed (exit $?)"; return 1; }
  [ -f "$D/$name/measurements.toml" ] || { log "$name: runs still to do"; return 1; }
  record "$name" target "$cal" "$(cal_info "$cal" base-case)" "$(cal_info "$cal" truth-seeds)" "$THREADS" "$PROCS" \
    "measurements.toml written" "$D/$name"
}

step_calibrate() {  # NAME CAL MEASUREMENTS|"" PROCS THREADS [RUN-OPTION...]: plan (once), run, report
  local name=$1 cal=$2 meas=$3 procs=$4 threads=$5 dir=$D/$1 mopt=()
  shift 5
  is_done "$name" && return 0
  [ -n "$meas" ] && mopt=(--measurements "$meas")
  log "$name: dem-calibrate plan/run/report $(rel "$cal") ${meas:+against $(rel "$meas")}"
  if [ ! -f "$dir/calibration.toml" ]; then
    timed "$name" "$BUILD/dem-calibrate" plan "$cal" "${mopt[@]}" --out "$dir" "${solver_opt[@]}" "${check_opt[@]}" ||
      { log "$name: plan failed"; return 1; }
  fi
  timed "$name" "$BUILD/dem-calibrate" run "$dir" -P "$procs" -T "$threads" --quiet "${solver_opt[@]}" "$@" ||
    { log "$name: dem-calibrate run failed (a failed run is retried by the next start)"; return 1; }
  [ -f "$dir/result.toml" ] || { log "$name: runs still to do"; return 1; }
  timed "$name" "$BUILD/dem-calibrate" report "$dir" || { log "$name: report failed"; return 1; }
  record "$name" calibrate "$cal" "$(cal_info "$cal" base-case)" "$(cal_info "$cal" seed)" "$threads" "$procs" \
    "$("$PY" "$HELP" result-line "$dir")" "$dir"
}

step_grid() {  # NAME COUNTS: a cell-centred grid over target 1's field and openings, run once, collected
  local name=$1 counts=$2 cal dir=$D/$1
  is_done "$name" && return 0
  cal=$(target_cal 1)
  mkdir -p "$D/designs"
  "$PY" "$HELP" grid-design "$cal" "$D/designs/$name.toml" --counts "$counts"
  log "$name: dem-sweep grid $counts over the field of $(rel "$cal")"
  if [ ! -f "$dir/manifest.csv" ]; then
    "$BUILD/dem-sweep" plan "$D/designs/$name.toml" --out "$dir" >> "$LOG" 2>&1 ||
      { log "$name: plan failed"; return 1; }
  fi
  timed "$name" "$BUILD/dem-sweep" run "$dir" -P "$PROCS" -T "$THREADS" --quiet "${solver_opt[@]}" ||
    { log "$name: dem-sweep run failed (failed rows are retried by the next start)"; return 1; }
  # shellcheck disable=SC2046
  timed "$name" "$BUILD/dem-sweep" collect "$dir" $(cal_info "$cal" collect-opts) ||
    { log "$name: collect failed"; return 1; }
  record "$name" grid "$D/designs/$name.toml" "$(cal_info "$cal" base-case)" "case seed" "$THREADS" "$PROCS" \
    "grid $counts" "$dir"
}

step_full120() {  # the full-size run of the paper stage's best point at 120 mm (checkpointed, resumable)
  local name=paper_full120 dir=$D/paper_full120 sets=()
  is_done "$name" && return 0
  [ -f "$D/paper_mid/result.toml" ] || { log "$name: needs the finished paper_mid calibration"; return 1; }
  local scale=()
  for kv in $PAPER_FULL_SCALE; do scale+=(--scale "$kv"); done
  for kv in $("$PY" "$HELP" best-sets "$D/paper_mid" "${scale[@]}"); do sets+=(--set "$kv"); done
  mkdir -p "$dir/runs"
  local h5=$dir/runs/full120.h5 threads_file=$dir/threads
  [ -f "$threads_file" ] && [ -f "$h5.ckpt" ] || echo "$PAPER_THREADS" > "$threads_file"  # resume on the same count
  log "$name: dem-run $PAPER_FULL_CASE ${sets[*]} at 0.12 m"
  local rc=0
  timed "$name" "${SOLVER:-$BUILD/dem-run}" "$ROOT/$PAPER_FULL_CASE" --set apparatus.slot_width_m=0.12 "${sets[@]}" \
    --set output.checkpoint_interval_s=0.25 --threads "$(cat "$threads_file")" --resume --quiet --out "$h5" || rc=$?
  [ "$rc" = 0 ] || [ "$rc" = 3 ] || { log "$name: dem-run exit $rc"; return 1; }
  "$BUILD/dem-angles" "$h5" --csv "$dir/angles.csv" >> "$LOG" 2>&1 || true
  local res
  res=$("$PY" - "$h5" "$dir/angles_by_opening.csv" <<'EOF'
import csv, sys, h5py
s = h5py.File(sys.argv[1], "r")["summary"].attrs
shear = aor = "n/a"
try:
    r = next(csv.DictReader(open(sys.argv[2])))
    shear, aor = r["shear_deg_mean"], r["aor_deg_mean"]
except (OSError, StopIteration, KeyError):
    pass
g = lambda k: s[k].decode() if isinstance(s[k], bytes) else str(s[k])
print("%s; mass loss %.3f kg; shear %s deg; AOR %s deg (paper at 120 mm: 7.23 kg, 78.57, 28.7)"
      % (g("flow_state"), float(s["mass_loss_kg"]), shear, aor))
EOF
)
  record "$name" full-size "$ROOT/$PAPER_FULL_CASE" "$ROOT/$PAPER_FULL_CASE" "case seed" "$(cat "$threads_file")" 1 \
    "${res//,/;}" "$dir"
}

step_diagnose_paper() {  # the discrepancy loop on the paper's data, over the paper_mid calibration's runs
  local name=paper_diag dir=$D/paper_diag cal=$D/paper_mid bases=()
  is_done "$name" && return 0
  [ -f "$cal/result.toml" ] || { log "$name: needs the finished paper_mid calibration"; return 1; }
  local m
  for m in "$cal"/*/manifest.csv; do [ -f "$(dirname "$m")/results.csv" ] && bases+=(--base-sweep "$(dirname "$m")"); done
  log "$name: dem-diagnose $(rel "$ROOT/$PAPER_DIAG") over ${#bases[@]} folders of paper_mid"
  timed "$name" "$BUILD/dem-diagnose" run "$ROOT/$PAPER_DIAG" --measurements "$ROOT/$PAPER_DIAG_MEAS" "${bases[@]}" \
    --out "$dir" -P "$PAPER_PROCS" -T "$PAPER_THREADS" --quiet "${solver_opt[@]}" ||
    { log "$name: dem-diagnose failed (exit $?; a rerun resumes)"; return 1; }
  [ -f "$dir/report.md" ] || { log "$name: no report"; return 1; }
  mkdir -p "$dir/report"
  cp "$dir"/report.md "$dir"/report.json "$dir/report/"
  cp "$dir"/*.png "$dir/report/" 2> /dev/null || true
  record "$name" diagnose "$ROOT/$PAPER_DIAG" "$ROOT/data/cases/paper_mid.toml" "diagnosis file's seeds" \
    "$PAPER_THREADS" "$PAPER_PROCS" "$(grep -m1 '^## Named cause' "$dir/report.md" | sed 's/^## Named cause: *//; s/[*]//g; s/,/;/g')" \
    "$dir" "$dir"/noise "$dir"/candidate_* "$dir"/confirm
}

run_small() {
  local t bad=0
  log "campaign start: stage small, $(n_targets) targets, grids $GRID_EQUAL and $GRID_10X, -P $PROCS -T $THREADS"
  for t in $(seq 1 "$(n_targets)"); do
    step_target "$t" || { bad=1; continue; }
    step_calibrate "cal$t" "$(target_cal "$t")" "$D/truth$t/measurements.toml" "$PROCS" "$THREADS" || bad=1
  done
  step_grid grid_equal "$GRID_EQUAL" || bad=1
  step_grid grid_10x "$GRID_10X" || bad=1
  if [ "$bad" = 0 ]; then log "stage small: nothing left to do"; else log "stage small: steps left; start again"; fi
  return $bad
}

run_paper() {
  log "campaign start: stage paper, -P $PAPER_PROCS -T $PAPER_THREADS"
  # shellcheck disable=SC2086
  step_calibrate paper_mid "$ROOT/$PAPER_CAL" "" "$PAPER_PROCS" "$PAPER_THREADS" $PAPER_RUN_OPTS || return 1
  step_diagnose_paper || return 1
  step_full120 || return 1
  log "stage paper: nothing left to do"
}

status_small() {
  local t name
  for t in $(seq 1 "$(n_targets)"); do
    for name in "truth$t" "cal$t"; do status_line "$name"; done
  done
  status_line grid_equal
  status_line grid_10x
}

status_line() {  # NAME: done (with its row), in progress (run files / rows) or to do
  local name=$1 dir=$D/$1
  if is_done "$name"; then
    local row
    row=$(grep "^$name," "$STEPS" | cut -d, -f8-13 | tr , ' ')
    echo "done         $name  $row (runs, ok, unstable, failed, run wall s, core-h)"
  elif [ -d "$dir" ]; then
    local planned=0 have=0 m
    for m in "$dir"/manifest.csv "$dir"/wave*/manifest.csv "$dir"/confirm/manifest.csv; do
      [ -f "$m" ] || continue
      planned=$(( planned + $(wc -l < "$m") - 1 ))
      have=$(( have + $(find "$(dirname "$m")/runs" -name '*.h5' 2> /dev/null | wc -l) ))
    done
    echo "in progress  $name  $have of $planned planned runs have a run file"
  else
    echo "to do        $name"
  fi
}

case "$verb" in
  start)
    if running; then echo "campaign already running (pid $(cat "$PIDFILE")); log $LOG"; exit 0; fi
    [ -x "$BUILD/dem-calibrate" ] || { echo "build first: bash scripts/setup.sh" >&2; exit 2; }
    # its own process group, so that `stop` ends the loop and every run it started
    setsid nohup bash "$0" run "$stage" > /dev/null 2>&1 &
    echo $! > "$PIDFILE"
    echo "campaign started (pid $!, stage $stage); log $LOG; bash $0 status $stage"
    ;;
  run)
    [ -x "$BUILD/dem-calibrate" ] || { echo "build first: bash scripts/setup.sh" >&2; exit 2; }
    case "$stage" in small) run_small ;; paper) run_paper ;; *) echo "stage: small or paper" >&2; exit 2 ;; esac
    ;;
  stop)
    if running; then
      # dem-calibrate and dem-sweep pass SIGTERM on to their runs; dem-run writes its checkpoint and exits.
      kill -TERM -- "-$(cat "$PIDFILE")" || true
      log "stop requested"
      echo "stop requested"
    else echo "not running"; fi
    ;;
  status)
    running && echo "running (pid $(cat "$PIDFILE")), log $LOG" || echo "not running"
    case "$stage" in
      small) status_small ;;
      paper) status_line paper_mid; status_line paper_diag; status_line paper_full120 ;;
      *) echo "stage: small or paper" >&2; exit 2 ;;
    esac
    ;;
  report)
    refresh_summary
    if [ -f "$RESULTS_DIR/summary.md" ]; then cat "$RESULTS_DIR/summary.md"; echo; echo "table: $SUMMARY"
    else echo "no results yet"; fi
    ;;
  *) echo "usage: $0 start|status|stop|run|report [small|paper]" >&2; exit 2 ;;
esac
