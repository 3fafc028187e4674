#!/bin/bash
# make demo: the whole assignment on the package's built-in data, step by step, then a
# summary of what was produced where. RVIZ=1 shows the RViz windows on $DISPLAY; otherwise
# RViz runs off-screen (Xvfb, software GL). Every ROS run uses a private master (port 11911
# or the next free one), never a roscore the user has on 11311.
set -eo pipefail
export PATH="/usr/bin:/bin:$PATH"
top="$(cd "$(dirname "$0")/.." && pwd)"
cd "$top"
pkg="$(sed -n 's:.*<name>\(.*\)</name>.*:\1:p' package.xml | head -1)"
rviz_opts=()
case "${RVIZ:-0}" in
  1|true|yes) rviz_opts=(--visible); rviz_note="RViz windows on $DISPLAY" ;;
  *) rviz_note="RViz off-screen (Xvfb, software GL)" ;;
esac
FER_RATE="${FER_RATE:-10}"
STAGE_DURATION="${STAGE_DURATION:-75}"
STAGE_SPEEDUP="${STAGE_SPEEDUP:-4}"
total=7
n=0
demo_start=$SECONDS

step() {
  n=$((n + 1))
  step_start=$SECONDS
  echo
  echo "==> [$n/$total] $*"
}
step_done() { echo "    ($((SECONDS - step_start)) s)"; }
trap 'echo "demo: step $n of $total failed (see the messages above)" >&2' ERR

run() { bash tools/rosenv "$@"; }

step "Workspace and data (package $pkg)"
if [ -z "${MAKELEVEL:-}" ]; then
  make --no-print-directory setup data
fi
for f in data/*.bag; do
  if [ -f "$f" ]; then printf '    %-58s %6s\n' "$f" "$(du -h "$f" | cut -f1)"; fi
done
step_done

step "Task 1: the turtle chase bags (process_turtle_chase.py)"
processed=()
for kind in second_turtle mouse; do
  case "$kind" in
    second_turtle) target=/turtle2/pose ;;
    mouse) target=/mouse/pose ;;
  esac
  for bag in data/chase_${kind}_*.bag; do
    case "$bag" in *_processed.bag) continue ;; esac
    [ -f "$bag" ] || { echo "demo: no data/chase_${kind}_*.bag (make data makes it)" >&2; exit 1; }
    echo "--- scripts/process_turtle_chase.py $bag $target --plot media/chase_$kind.png"
    run scripts/process_turtle_chase.py "$bag" "$target" --plot "media/chase_$kind.png"
    processed+=("${bag%.bag}_processed.bag")
  done
done
step_done

step "Tasks 2-4: map the FER bag (fer.launch, accumulation on, $rviz_note)"
run python3 tools/screenshot.py fer "${rviz_opts[@]}" --rate "$FER_RATE"
step_done

step "Task 4 h): explore Stage with the autopilot and record it (stage.launch, $rviz_note)"
run python3 tools/screenshot.py stage "${rviz_opts[@]}" --duration "$STAGE_DURATION" \
  --speedup "$STAGE_SPEEDUP" --record bags/stage_exploration
step_done

step "Beyond the assignment: occupancy grids from known poses (bag_to_map.py)"
make --no-print-directory grids
step_done

step "The tf trees and the answer sheet (scripts/bag_tf_tree.py, tools/make_answers.py)"
make --no-print-directory tf-trees answers
step_done

step "The submission archive (tools/make_submission.py, tools/check_submission.py)"
run python3 tools/make_submission.py
run python3 tools/check_submission.py "$pkg.zip"
step_done

trap - ERR
echo
echo "==> Done in $((SECONDS - demo_start)) s. Produced:"
show() {
  if [ -e "$1" ]; then printf '    %-58s %6s  %s\n' "$1" "$(du -h "$1" | cut -f1)" "$2"; fi
}
for f in "${processed[@]}"; do show "$f" "Task 1 output of this run (data/, not committed)"; done
for f in bags/chase_*_processed.bag; do show "$f" "Task 1 processed bags (committed)"; done
show media/map_fer.png "Task 4 h) RViz screenshot of this run, FER bag"
show media/map_stage.png "Task 4 h) RViz screenshot of this run, Stage"
for f in bags/stage_exploration_*.bag; do show "$f" "Task 4 h) Stage recording of this run (/tf, /base_scan; replaces the old one)"; done
for f in media/chase_*.png; do show "$f" "Task 1 the chase drawn (process_turtle_chase.py --plot)"; done
for f in media/tf_tree_*.png; do show "$f" "Task 2 a) the tf tree drawn from the bag (bag_tf_tree.py)"; done
for f in media/map_fer_grid.png media/map_stage_grid.png media/map_intel.png \
    media/map_aces.png; do
  show "$f" "occupancy grid with the trajectory (bag_to_map.py; PGM + YAML in data/grids/)"
done
show media/answers.md "the written answers"
show "$pkg.zip" "the submission (make check-submission checks it)"
echo "    RViz configurations: rviz/lab3.rviz, rviz/lab3_stage.rviz;" \
  "by hand: roslaunch $pkg fer.launch rviz:=true"
