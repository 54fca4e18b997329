#!/usr/bin/env bash
# Everything scripts/setup.sh installs and builds, plus what only the benchmarks need: Debian's LIGGGHTS 3.8
# (the peer solver, with Open MPI), matplotlib for the growth plot and scipy for the agreement matrix's exact
# tests. The toolkit itself never uses them.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
need=()
for p in liggghts python3-matplotlib python3-scipy; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if ((${#need[@]})); then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}"
fi
