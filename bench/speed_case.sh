# The speed case of the benchmarks (sourced by side_by_side.sh and concurrent_runs.sh, which set ROOT, BUILD and
# OUT): a settled packing of the case, saved once under $OUT, then 0.05 s closed and 0.15 s of flow from it.
# speed_case CASE sets SPEED_CF (the case file) and SPEED_SETS (the dem-run options); CASE is small or medium10k.
speed_case() {
  case "$1" in
    small) SPEED_CF=$ROOT/data/cases/small.toml ;;
    medium10k) SPEED_CF=$ROOT/bench/cases/medium10k.toml ;;
    *) echo "unknown case '$1' in CASES (allowed: small, medium10k)" >&2; return 2 ;;
  esac
  local pk="$OUT/packing_$1.h5"
  [ -f "$pk" ] || "$BUILD/dem-run" "$SPEED_CF" --threads 2 --quiet --set time.flow_time_s=0.001 \
    --save-packing "$pk" --out "$OUT/packing_run_$1.h5" > /dev/null
  # A KE threshold of 0 never holds, so the flaps open at settle_max in ours as in a LIGGGHTS deck.
  SPEED_SETS=(--set fill.packing_file=\"$pk\" --set fill.settle_min_time_s=0 --set fill.settle_max_time_s=0.05
              --set time.flow_time_s=0.15 --set 'output.snapshot_times_s=[]' --set fill.settle_ke_per_mass_j_kg=0)
}
