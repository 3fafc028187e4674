#!/bin/bash
# The occupancy grid pictures of media/ (make grids, and a step of make demo): bag_to_map.py
# on the FER bag, on the latest Stage recording in bags/, and, when ../shared/data/real is
# there, on the Intel and ACES CARMEN logs (converted by make real-bags). map_server's PGM and
# YAML stay in data/grids/; each picture is copied to media/<name>.png.
set -eo pipefail
export PATH="/usr/bin:/bin:$PATH"
top="$(cd "$(dirname "$0")/.." && pwd)"
cd "$top"
mkdir -p data/grids

grid() {  # grid BAG NAME
  echo "--- scripts/bag_to_map.py $1 -o data/grids/$2"
  bash tools/rosenv scripts/bag_to_map.py "$1" -o "data/grids/$2"
  cp "data/grids/$2.png" "media/.$2.png.tmp"
  mv "media/.$2.png.tmp" "media/$2.png"
}

grid data/fer-bc-ground-floor.bag map_fer_grid
stage_bags=(bags/stage_exploration_*.bag)
[ -f "${stage_bags[-1]}" ] || { echo "make_grids: no bags/stage_exploration_*.bag" >&2; exit 1; }
grid "${stage_bags[-1]}" map_stage_grid
if [ -d ../shared/data/real ]; then
  make --no-print-directory real-bags
  grid data/intel-corrected.bag map_intel
  grid data/aces-corrected.bag map_aces
else
  echo "(no ../shared/data/real: the Intel and ACES maps are skipped)"
fi
