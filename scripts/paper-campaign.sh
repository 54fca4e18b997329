#!/usr/bin/env bash
# The paper-case campaign (docs/paper-case.md): long dem-run runs listed in a plan file, one after another in the
# background, each with checkpoints so that a stopped or killed campaign resumes where it was. Each finished run
# adds one row with its provenance (commit, case, overrides, seed, threads, wall and simulated time, why it
# stopped) and its results (mass loss, shear angle, AOR, flow state) to the results table, which is committed
# at once, so that a fresh machine loses at most the runs in flight.
#
# Usage: bash scripts/paper-campaign.sh start [PLAN]   # start or resume in the background (returns at once)
#        bash scripts/paper-campaign.sh status [PLAN]  # done / in flight (simulated time reached) / to do
#        bash scripts/paper-campaign.sh stop           # checkpoint and stop the run in flight
#        bash scripts/paper-campaign.sh run [PLAN]     # the same work in the foreground
# PLAN (default scripts/paper-campaign.plan): one run per line, `NAME CASE [KEY=VALUE ...]` (dem-run --set
# overrides); `#` starts a comment. Env: CAMPAIGN_DIR (run files, logs; default /work/campaign), THREADS (2),
# RESULTS (default data/paper/campaign_results.csv), COMMIT_RESULTS (1: git-commit the table after each run).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$ROOT/build}
CAMPAIGN_DIR=${CAMPAIGN_DIR:-/work/campaign}
THREADS=${THREADS:-2}
RESULTS=${RESULTS:-$ROOT/data/paper/campaign_results.csv}
COMMIT_RESULTS=${COMMIT_RESULTS:-1}
verb=${1:-status}
PLAN=${2:-$ROOT/scripts/paper-campaign.plan}
PIDFILE=$CAMPAIGN_DIR/campaign.pid
LOG=$CAMPAIGN_DIR/campaign.log
HEADER="name,case,overrides,seed,threads,commit,status,stop_reason,flow_state,mass_initial_kg,mass_loss_kg,shear_deg,aor_deg,flow_time_s,steps,particles,wall_s,finished_utc,shear_front_deg,shear_bulk_deg,ended_flow_time_s,ended_wall_s,ended_mass_loss_kg,ended_shear_deg,ended_aor_deg,ended_shear_bulk_deg,bed_height_m,shear_front_bed_deg,fill"

[ -f "$PLAN" ] || { echo "plan file not found: $PLAN" >&2; exit 2; }
mkdir -p "$CAMPAIGN_DIR"

plan_lines() { sed -e 's/#.*//' -e '/^[[:space:]]*$/d' "$PLAN"; }
is_done() { [ -f "$RESULTS" ] && cut -d, -f1 "$RESULTS" | grep -qx "$1"; }

running() { [ -f "$PIDFILE" ] && kill -0 "$(cat "$PIDFILE")" 2> /dev/null; }

# One angle of one depth region (docs/angles.md "Depth regions") of one snapshot (default the final one): the
# mean of the two sides, or empty.
region_angle() {  # run-file region column [snapshot]
  local snap=${4:-} out="$CAMPAIGN_DIR/$(basename "$1" .h5).angles_$2${4:+_$4}.csv"
  # Once per run file, region and snapshot: each of its angles reads the same table.
  [ "${out%.csv}_by_opening.csv" -nt "$1" ] ||
    "$BUILD/dem-angles" "$1" --depth-region "$2" ${snap:+--snapshot "$snap"} --csv "$out" > /dev/null 2>> "$LOG" || true
  /usr/bin/python3 -c 'import csv, sys
try: print(next(csv.DictReader(open(sys.argv[1])))[sys.argv[2]])
except (OSError, StopIteration, KeyError): print("")' "${out%.csv}_by_opening.csv" "$3"
}

# Where a run with stop.snapshot_when_discharged would have stopped (docs/case-file.md "End of the run"): flow
# time and wall time then (dem-run's, from its last start, plus the earlier starts' wall seconds), the mass lost by
# then, and the angles of its snapshot; six empty fields if it has none.
ended_fields() {  # run-file earlier-starts-wall-seconds
  local at
  at=$(/usr/bin/python3 - "$1" "$2" <<'EOF'
import sys, h5py, numpy as np
earlier = float(sys.argv[2])
with h5py.File(sys.argv[1], "r") as f:
    s, m, lc = f["summary"].attrs, f["metadata"].attrs, f["loadcell"]
    t = float(s.get("discharge_ended_time_s", -1.0))
    labels = [f["snapshots"][k].attrs.get("label", b"") for k in f["snapshots"]]
    labels = [l.decode() if isinstance(l, bytes) else str(l) for l in labels]
    if t < 0 or "discharge_ended" not in labels:
        print(",,")
    else:
        ts, mu = np.asarray(lc["time_s"]), np.asarray(lc["mass_upper_kg"])
        i = int(np.argmin(np.abs(ts - t)))
        wall = float(s.get("discharge_ended_wall_s", -1.0))
        print("%.3f,%s,%.4f" % (t - float(m["flap_open_time_s"]), "%.0f" % (earlier + wall) if wall >= 0 else "",
                                float(s["mass_initial_kg"]) - mu[i]))
EOF
)
  if [ "$at" = ",," ]; then echo ",,,,,"; return; fi
  echo "$at,$(region_angle "$1" all shear_deg_mean discharge_ended),$(region_angle "$1" all aor_deg_mean discharge_ended),$(region_angle "$1" bulk shear_deg_mean discharge_ended)"
}

record() {  # name case overrides run-file wall-seconds -> one row appended to RESULTS, then committed
  local name=$1 case=$2 ov=$3 h5=$4 wall=$5 angles="$CAMPAIGN_DIR/$1.angles.csv"
  "$BUILD/dem-angles" "$h5" --csv "$angles" > /dev/null 2>> "$LOG" || true
  local shear_front shear_bulk
  shear_front=$(region_angle "$h5" front shear_deg_mean)
  shear_bulk=$(region_angle "$h5" bulk shear_deg_mean)
  local shear_front_bed bed_fill bed_height fill
  shear_front_bed=$(region_angle "$h5" front_bed shear_deg_mean)
  # The bed when the flaps opened, and the fill protocol of the case as run (its /case toml): "none" or
  # "cohesionless xFACTOR" (docs/case-file.md, "Filling").
  bed_fill=$(/usr/bin/python3 - "$h5" 2>> "$LOG" <<'EOF'
import sys, tomllib, h5py
with h5py.File(sys.argv[1], "r") as f:
    toml = f["case"].attrs["toml"]
    fill = tomllib.loads(toml.decode() if isinstance(toml, bytes) else str(toml)).get("fill", {})
    mode = fill.get("compaction", "none")
    label = mode if mode == "none" else "%s x%g" % (mode, fill.get("compaction_friction_factor", 0.0))
    print("%.4f,%s" % (float(f["metadata"].attrs["settled_bed_height_m"]), label))
EOF
) || bed_fill=","
  IFS=, read -r bed_height fill <<< "$bed_fill"
  local ended
  ended=$(ended_fields "$h5" "$(head -n -1 "$CAMPAIGN_DIR/$name.wall_s" 2> /dev/null | awk '{s += $1} END {print s + 0}')")
  local row
  row=$(/usr/bin/python3 - "$h5" "${angles%.csv}_by_opening.csv" <<'EOF'
import csv, sys, h5py
h5, by = sys.argv[1], sys.argv[2]
with h5py.File(h5, "r") as f:
    s, m = f["summary"].attrs, f["metadata"].attrs
    g = lambda a, k, d="": (a[k].decode() if isinstance(a[k], bytes) else str(a[k])) if k in a else d
    shear = aor = ""
    try:
        r = next(csv.DictReader(open(by)))
        shear, aor = r["shear_deg_mean"], r["aor_deg_mean"]
    except (OSError, StopIteration, KeyError):
        pass
    flow = float(m["end_time_s"]) - float(m["flap_open_time_s"]) if "end_time_s" in m else float("nan")
    print(",".join([g(m, "seed"), g(m, "threads"), g(s, "status"), g(s, "stop_reason"), g(s, "flow_state"),
                    "%.4f" % float(s["mass_initial_kg"]), "%.4f" % float(s["mass_loss_kg"]), shear, aor,
                    "%.3f" % flow, g(m, "steps"), g(m, "particle_count")]))
EOF
)
  IFS=, read -r seed threads status stop flow mi ml shear aor ft steps n <<< "$row"
  [ -f "$RESULTS" ] || echo "$HEADER" > "$RESULTS"
  local have want pad
  have=$(head -n 1 "$RESULTS" | tr -cd , | wc -c)
  want=$(echo "$HEADER" | tr -cd , | wc -c)
  if [ "$have" -lt "$want" ]; then  # a table from before the later columns: pad its rows with empty fields
    pad=$(printf ',%.0s' $(seq $((want - have))))
    sed -i -e "1s/.*/$HEADER/" -e "2,\$s/\$/$pad/" "$RESULTS"
  fi
  echo "$name,$(basename "$case"),${ov// /;},$seed,$threads,$(git -C "$ROOT" rev-parse --short HEAD),$status,$stop,$flow,$mi,$ml,$shear,$aor,$ft,$steps,$n,$wall,$(date -u +%FT%TZ),$shear_front,$shear_bulk,$ended,$bed_height,$shear_front_bed,$fill" >> "$RESULTS"
  if [ "$COMMIT_RESULTS" = 1 ]; then
    git -C "$ROOT" add "$RESULTS" &&
      git -C "$ROOT" commit -q -m "data/paper: campaign run $name finished (paper-campaign.sh)" -- "$RESULTS" ||
      echo "warning: could not commit $RESULTS" >> "$LOG"
  fi
}

run_all() {
  echo "$(date -u +%FT%TZ) campaign start: $PLAN, $THREADS threads" >> "$LOG"
  while read -r name case rest; do
    is_done "$name" && continue
    local sets=()
    for kv in $rest; do sets+=(--set "$kv"); done
    local h5="$CAMPAIGN_DIR/$name.h5" t0
    t0=$(date +%s)
    echo "$(date -u +%FT%TZ) $name: $case $rest" >> "$LOG"
    # --resume continues from $h5.ckpt when a checkpoint exists; the case's own checkpoint interval applies,
    # at least every 0.25 s of simulated time.
    # Wall seconds summed over every start of this run (a resumed run's earlier starts included).
    local wall_file="$CAMPAIGN_DIR/$name.wall_s"
    # A run resumes on the thread count it started with (results are reproducible per count).
    local threads_file="$CAMPAIGN_DIR/$name.threads"
    [ -f "$threads_file" ] && [ -f "$h5.ckpt" ] || echo "$THREADS" > "$threads_file"
    # A start that was killed outright (the machine or its job ended) logged no wall time: count it up to its last
    # checkpoint, the work this start resumes from.
    local started_file="$CAMPAIGN_DIR/$name.started_at"
    if [ -f "$started_file" ] && [ -f "$h5.ckpt" ]; then
      local lost=$(( $(date -r "$h5.ckpt" +%s) - $(cat "$started_file") ))
      [ "$lost" -gt 0 ] && echo "$lost" >> "$wall_file"
    fi
    echo "$t0" > "$started_file"
    if "$BUILD/dem-run" "$ROOT/$case" "${sets[@]}" --set output.checkpoint_interval_s=0.25 \
         --threads "$(cat "$threads_file")" --resume --quiet --out "$h5" >> "$LOG" 2>&1; then
      echo $(( $(date +%s) - t0 )) >> "$wall_file"; rm -f "$started_file"
      record "$name" "$case" "$rest" "$h5" "$(awk '{s += $1} END {print s}' "$wall_file")"
      echo "$(date -u +%FT%TZ) $name: done" >> "$LOG"
    else
      rc=$?
      echo $(( $(date +%s) - t0 )) >> "$wall_file"; rm -f "$started_file"
      echo "$(date -u +%FT%TZ) $name: dem-run exit $rc" >> "$LOG"
      [ "$rc" = 5 ] && return 5  # interrupted (checkpoint written): leave the rest for the next start
      [ -f "$h5" ] && record "$name" "$case" "$rest" "$h5" "$(awk '{s += $1} END {print s}' "$wall_file")"  # unstable
    fi
  done < <(plan_lines)
  echo "$(date -u +%FT%TZ) campaign: nothing left to do" >> "$LOG"
}

case "$verb" in
  start)
    if running; then echo "campaign already running (pid $(cat "$PIDFILE")); log $LOG"; exit 0; fi
    [ -x "$BUILD/dem-run" ] || { echo "build first: bash scripts/setup.sh" >&2; exit 2; }
    setsid nohup bash "$0" run "$PLAN" > /dev/null 2>&1 &
    echo $! > "$PIDFILE"
    echo "campaign started (pid $!); log $LOG; bash $0 status"
    ;;
  run) run_all ;;
  stop)
    if running; then
      # dem-run (the loop's child) writes a checkpoint on SIGTERM and exits 5; the loop logs it and stops.
      pkill -TERM -P "$(cat "$PIDFILE")" -x dem-run || true
      echo "stop requested"
    else echo "not running"; fi
    ;;
  status)
    running && echo "running (pid $(cat "$PIDFILE")), log $LOG" || echo "not running"
    while read -r name case rest; do
      if is_done "$name"; then
        echo "done     $name  $(grep "^$name," "$RESULTS" | cut -d, -f7-13,17)"
      elif [ -f "$CAMPAIGN_DIR/$name.h5.ckpt" ]; then
        echo "started  $name  (checkpoint $(date -r "$CAMPAIGN_DIR/$name.h5.ckpt" -u +%FT%TZ))"
      else
        echo "to do    $name  $case $rest"
      fi
    done < <(plan_lines)
    ;;
  *) echo "usage: $0 start|status|stop|run [PLAN]" >&2; exit 2 ;;
esac
