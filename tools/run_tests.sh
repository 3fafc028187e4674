#!/bin/bash
# Every check of the package: flake8, catkin_lint, Python 3.8 compatibility, pytest unit
# tests (no master), the Noetic lane (the unit tests and the commands on ROS Noetic's
# Python 3.8 and library versions, tools/noetic_lane.sh), rostest suites, and the
# integration tests (pytest, each running its own master, Xvfb, RViz). Runs them all,
# fails if any fails, ends with one summary line.
#   tools/run_tests.sh                   everything
#   STAGES="unit rostest" tools/run_tests.sh
#   ROSTESTS="test/a.test" tools/run_tests.sh   only these suites
#   PYTEST_ADDOPTS='-k name' tools/run_tests.sh   only some pytest tests
#   LAB3_RESULTS=DIR: where the JUnit results go (default: the workspace's test_results/)
#   LAB3_SERIAL=1: run the unit tests and the Noetic lane before the rostests, not alongside
#   LAB3_SKIP_NOETIC=1: skip the Noetic lane (the summary line says so)
# The unit tests and then the Noetic lane (no master, no sim time) run alongside the
# rostests: the rostests spend most of their time waiting on sim time, and each rostest
# has its own master on its own port, so the lanes do not meet; the rostests hold on a
# busy machine by design. Once those stages are done, their lane runs rostest suites too,
# each suite in one lane or the other: never more than two lanes at once.
set -o pipefail
export PATH="/usr/bin:/bin:$PATH"
top="$(cd "$(dirname "$0")/.." && pwd)"
cd "$top"
# shellcheck disable=SC1091
source env.sh || exit 1
# rostest's master and nodes find each other by host name; where it does not resolve
# (a container, a chroot), use the loopback name.
getent hosts "$(hostname)" >/dev/null 2>&1 || export ROS_HOSTNAME="${ROS_HOSTNAME:-localhost}"
pkg="$(sed -n 's:.*<name>\(.*\)</name>.*:\1:p' package.xml | head -1)"
stages="${STAGES:-flake8 catkin_lint py38 unit noetic rostest integration}"
results="${LAB3_RESULTS:-$LAB3_WS/test_results}"
rm -rf "$results"
mkdir -p "$results"
failed_checks=()
passed_checks=()
skipped_checks=()

check() {  # check NAME COMMAND...: a check that passes or fails as a whole
  local name="$1"; shift
  echo "=== $name"
  if "$@"; then passed_checks+=("$name"); else failed_checks+=("$name"); echo "=== $name FAILED"; fi
}

py_files() {
  git ls-files --cached --others --exclude-standard -- '*.py' 2>/dev/null \
    | while read -r f; do [ -f "$f" ] && echo "$f"; done
  grep -rlI --exclude-dir=.git --exclude-dir=.ws --exclude-dir=data \
    -e '^#!/usr/bin/env python3' scripts tools test bench 2>/dev/null | grep -v '\.py$' || true
}

run_py38() {
  local py38 files
  py38="$(ls -d "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.8.*/bin/python3 2>/dev/null \
    | sort -V | tail -1)"  # the interpreter tools/noetic_lane.sh picks
  mapfile -t files < <(py_files | sort -u)
  if [ -n "$py38" ]; then
    echo "compiling ${#files[@]} files with $py38"
    "$py38" - "${files[@]}" <<'PY' || return 1
import sys
ok = True
for path in sys.argv[1:]:
    try:
        with open(path, 'rb') as f:
            compile(f.read(), path, 'exec')
    except SyntaxError as err:
        print('%s:%s: %s' % (path, err.lineno, err.msg))
        ok = False
sys.exit(0 if ok else 1)
PY
  fi
  # vermin finds 3.9+ APIs (not only syntax); it comes from PyPI into the workspace's venv/.
  if [ ! -x "$LAB3_WS"/venv/bin/vermin ]; then
    /usr/bin/python3 -m venv "$LAB3_WS/venv" >/dev/null 2>&1 || python3 -m venv "$LAB3_WS/venv"
    "$LAB3_WS"/venv/bin/pip install -q vermin >/dev/null 2>&1 || true
  fi
  if [ -x "$LAB3_WS"/venv/bin/vermin ]; then
    "$LAB3_WS"/venv/bin/vermin --no-tips --violations -t=3.8- --eval-annotations \
      --backport typing "${files[@]}" || return 1
    echo "vermin: every file runs on Python 3.8"
  elif [ -z "$py38" ]; then
    echo "py38: neither a Python 3.8 interpreter nor vermin is available" >&2
    return 1
  fi
}

run_pytest() {  # run_pytest FOLDER: one pytest suite, its JUnit file named after it
  /usr/bin/python3 -m pytest -q -p no:cacheprovider "test/$1" \
    --junitxml="$results/pytest-$1.xml"
}

children_cpu() {  # children_cpu PID: CPU seconds of that process's finished children
  local stat
  read -r -a stat < "/proc/$1/stat"
  echo $(( (stat[15] + stat[16]) / $(getconf CLK_TCK) ))
}

# The suites to run, in order. Each lane runs those no lane has claimed yet: mkdir is
# atomic, so each suite is claimed by one lane.
if [ -n "${ROSTESTS:-}" ]; then read -r -a suites <<<"$ROSTESTS"; else suites=(test/*.test); fi
claims="$results/.rostest_claims"
mkdir -p "$claims"

run_rostest() {  # run_rostest NAME: one suite, its log and its CPU seconds beside the results
  # In a subshell of its own, whose only child is rostest: its children's CPU is the suite's
  # (a lane's shell also reaps the other lane when it ends).
  (
    rostest --results-base-dir="$results" "$pkg" "$1" > "$results/$1.log" 2>&1
    rc=$?
    children_cpu "$BASHPID" > "$results/$1.cpu"
    exit $rc
  )
}

rostest_lane() {  # run the suites no other lane has claimed; fails if any failed
  local f rc=0 name start
  for f in "${suites[@]}"; do
    [ -f "$f" ] || continue
    name="$(basename "$f")"
    mkdir "$claims/$name" 2>/dev/null || continue
    start=$SECONDS
    if run_rostest "$name"; then
      printf -- '--- rostest %s\n    ok (%d s; %s s of CPU)\n' "$name" \
        $((SECONDS - start)) "$(cat "$results/$name.cpu")"
    else
      rc=1
      printf -- '--- rostest %s\n    FAILED (%d s; %s s of CPU); log: %s\n%s\n' "$name" \
        $((SECONDS - start)) "$(cat "$results/$name.cpu")" "$results/$name.log" \
        "$(tail -40 "$results/$name.log")"
    fi
  done
  return $rc
}

run_stage() {  # run_stage NAME: the command of a stage that may run alongside the rostests
  case "$1" in
    unit) run_pytest unit ;;
    noetic) bash tools/noetic_lane.sh "$results" ;;
  esac
}

skip_noetic=""
[ "${LAB3_SKIP_NOETIC:-}" != 1 ] || skip_noetic=1
# The stages that run in the background lane, one after the other, while the rostests run:
# unit and noetic where they come before rostest.
alongside=()
if [ "${LAB3_SERIAL:-0}" != 1 ] && [[ " $stages " == *" rostest "* ]]; then
  for stage in $stages; do
    case "$stage" in
      rostest) break ;;
      unit) alongside+=(unit) ;;
      noetic) [ -n "$skip_noetic" ] || alongside+=(noetic) ;;
    esac
  done
fi
background_pid=""
tree_of() {  # tree_of PID: that process and everything under it, parents first
  local child
  echo "$1"
  for child in $(pgrep -P "$1"); do tree_of "$child"; done
}
kill_tree() {  # kill_tree PID: stop the whole tree at once (a parent stopped alone starts more)
  # shellcheck disable=SC2046
  kill -TERM $(tree_of "$1") 2>/dev/null
}
# Ctrl-C or a kill stops the background lane too: started with '&' by this non-interactive
# shell, it ignores SIGINT and would go on running suites.
stop() {  # stop STATUS
  [ -z "$background_pid" ] || kill_tree "$background_pid"
  exit "$1"
}
trap 'stop 130' INT
trap 'stop 143' TERM

start_background() {  # once: the alongside stages, then rostest suites; output to files
  [ -z "$background_pid" ] || return 0
  echo "=== ${alongside[*]} (alongside the rostests, then rostest suites; the output follows theirs)"
  (
    for stage in "${alongside[@]}"; do
      start=$SECONDS
      run_stage "$stage" > "$results/$stage.out" 2>&1
      echo "$? $((SECONDS - start))" > "$results/$stage.status"
    done
    rostest_lane > "$results/rostest_second_lane.out" 2>&1
    echo $? > "$results/rostest_second_lane.rc"
  ) &
  background_pid=$!
}

rostest_stage() {  # the rostest stage: this lane's suites, then those the background lane ran
  local rc=0
  rostest_lane || rc=1
  [ -n "$background_pid" ] || return $rc
  wait "$background_pid"
  background_pid=""
  if [ -s "$results/rostest_second_lane.out" ]; then
    echo "=== rostest (the suites run in the second lane, once its stages were done)"
    cat "$results/rostest_second_lane.out"
  fi
  [ "$(cat "$results/rostest_second_lane.rc" 2>/dev/null)" = 0 ] || rc=1
  return $rc
}

report_background() {  # the output and verdict of each stage the background lane ran
  local stage status seconds
  for stage in "${alongside[@]}"; do
    read -r status seconds < "$results/$stage.status" || status=1
    echo "=== $stage (${seconds:-?} s)"
    cat "$results/$stage.out"
    if [ "$status" = 0 ]; then
      passed_checks+=("$stage")
    else
      failed_checks+=("$stage")
      echo "=== $stage FAILED"
    fi
  done
}

for stage in $stages; do
  case "$stage" in
    flake8) check flake8 /usr/bin/python3 -m flake8 . ;;
    catkin_lint) check catkin_lint catkin_lint -W2 --strict --offline "$LAB3_WS/src/$pkg" ;;
    py38) check py38 run_py38 ;;
    unit | noetic)
      if [ "$stage" = noetic ] && [ -n "$skip_noetic" ]; then
        echo "=== noetic skipped (LAB3_SKIP_NOETIC=1)"
        skipped_checks+=(noetic=LAB3_SKIP_NOETIC=1)
      elif [[ " ${alongside[*]} " == *" $stage "* ]]; then
        start_background
      else
        check "$stage" run_stage "$stage"
      fi ;;
    rostest) check rostest rostest_stage; report_background ;;
    integration) check integration run_pytest integration ;;
    *) echo "unknown stage $stage" >&2; failed_checks+=("$stage") ;;
  esac
done

/usr/bin/python3 tools/test_summary.py "$results" --passed-checks "${passed_checks[*]}" \
  --failed-checks "${failed_checks[*]}" --skipped-checks "${skipped_checks[*]}"
