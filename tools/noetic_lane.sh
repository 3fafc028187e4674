#!/bin/bash
# The Noetic lane of make test: the unit tests (test/unit) and the package's commands end to
# end (test/noetic) on ROS Noetic's Python 3.8 and its numpy, matplotlib, Pillow and PyYAML.
#   tools/noetic_lane.sh [RESULTS_DIR]   (JUnit file: RESULTS_DIR/pytest-noetic.xml)
#   LAB3_NOETIC_PYTHON=PATH: the Python to build on (default: pyenv's newest of the version
#     the requirements' first line names, 3.8)
#   PYTEST_ADDOPTS='-k name': only some tests
# The libraries come from PyPI, exactly test/noetic/requirements.txt, into a venv in the
# catkin workspace ($LAB3_WS/noetic/venv), made when missing or when the list changed.
# ROS comes from this machine: its pure-Python packages, linked one by one into
# $LAB3_WS/noetic/ros (all of Debian's dist-packages would bring its numpy, built for its
# own Python), and the workspace's generated messages. Compiled ROS modules are built for
# the machine's Python only: the tests that need tf2_py or PyKDL skip here, saying so
# (test/lab3_testing/compiled_ros.py); roslz4 has a stand-in (lz4_stream.py).
set -o pipefail
export PATH="/usr/bin:/bin:$PATH"
top="$(cd "$(dirname "$0")/.." && pwd)"
cd "$top" || exit 1
# shellcheck disable=SC1091
source env.sh || exit 1
results="${1:-$LAB3_WS/test_results}"
mkdir -p "$results"
lane="$LAB3_WS/noetic"
venv="$lane/venv"
requirements="test/noetic/requirements.txt"
# This machine's ROS Python packages the tests and commands import, each pure Python (tf,
# tf2_ros and tf2_geometry_msgs import compiled ones: tests that need them skip).
ros_packages=(catkin catkin_pkg genmsg genpy rosbag rosclean roscpp rosgraph roslaunch roslib
  rosmaster rospkg rospy geometry_msgs nav_msgs rosgraph_msgs sensor_msgs std_msgs std_srvs tf2_msgs
  visualization_msgs actionlib_msgs laser_geometry tf tf2_geometry_msgs tf2_ros)
dist_packages=/usr/lib/python3/dist-packages

fail() {  # one line on stderr, and the lane fails
  echo "noetic: $*" >&2
  exit 1
}

version="$(sed -n '1s/^# Python \([0-9]*\.[0-9]*\)$/\1/p' "$requirements")"
[ -n "$version" ] || fail "$requirements does not start with '# Python X.Y'"
pyenv_versions="${PYENV_ROOT:-$HOME/.pyenv}/versions"
python="${LAB3_NOETIC_PYTHON:-$(ls -d "$pyenv_versions/$version".*/bin/python3 2>/dev/null \
  | sort -V | tail -1)}"
if [ -z "$python" ] || [ "$("$python" -c 'import sys; print("%d.%d" % sys.version_info[:2])' \
    2>/dev/null)" != "$version" ]; then
  fail "no Python $version interpreter (${python:-none found}) to make the lane's venv with;" \
    "install one (pyenv install $version) or set LAB3_NOETIC_PYTHON, or skip the lane with" \
    "LAB3_SKIP_NOETIC=1"
fi

# The venv: made again when the requirements or the interpreter changed. Its stamp is
# written last, so a venv left half-made by a failure or a stop is made again.
stamp="$(sha1sum "$requirements" | cut -c1-40) $python"
if [ "$(cat "$venv/.lab3_stamp" 2>/dev/null)" != "$stamp" ]; then
  echo "noetic: making the venv $venv (Python $version, $requirements from PyPI)"
  rm -rf "$venv"
  mkdir -p "$lane"
  log="$lane/venv.log"
  "$python" -m venv "$venv" > "$log" 2>&1 \
    || fail "cannot make a venv with $python (its log: $log)"
  # --no-deps: exactly the listed versions, nothing pip would pick by itself.
  if ! "$venv/bin/python" -m pip install --no-deps --disable-pip-version-check \
      -r "$requirements" >> "$log" 2>&1; then
    rm -rf "$venv"
    fail "cannot install $requirements from PyPI into $venv:" \
      "$(grep -E '^ERROR' "$log" | tail -1) (the whole log: $log)"
  fi
  "$venv/bin/python" -m pip check >> "$log" 2>&1 \
    || fail "$requirements is not a consistent set: $(tail -1 "$log")"
  echo "$stamp" > "$venv/.lab3_stamp"
fi

# The ROS packages, linked afresh each run, with the roslz4 stand-in.
rm -rf "$lane/ros"
mkdir -p "$lane/ros"
for package in "${ros_packages[@]}"; do
  [ -d "$dist_packages/$package" ] || fail "$dist_packages/$package is missing (make setup)"
  if [ -n "$(find "$dist_packages/$package" -name '*.so' -print -quit)" ]; then
    fail "$dist_packages/$package has a compiled module: it cannot be linked into the lane"
  fi
  ln -s "$dist_packages/$package" "$lane/ros/$package"
done
ln -s "$top/test/lab3_testing/lz4_stream.py" "$lane/ros/roslz4.py"
# Only the venv's Python reads this: the machine's own (/usr/bin/python3, which some tests
# run) keeps its real roslz4 and its own byte code. The lane's byte code goes to the
# workspace, not beside Debian's files (which are not the lane's to write).
site="$("$venv/bin/python" -c 'import site; print(site.getsitepackages()[0])')"
{
  echo "$lane/ros"
  echo "import sys; sys.pycache_prefix = '$lane/pycache'; sys.dont_write_bytecode = False"
} > "$site/lab3_noetic.pth"

# The venv first on PATH: the scripts' #!/usr/bin/env python3 finds its Python.
export PATH="$venv/bin:$PATH"
export LAB3_NOETIC_LANE=1
versions="$(grep -E '^(numpy|matplotlib|Pillow|PyYAML)==' "$requirements" | tr '\n' ' ')"
echo "noetic: $(python3 --version) ($(command -v python3)); $versions"
python3 -m pytest -q -p no:cacheprovider -rfEsx test/unit test/noetic \
  --junitxml="$results/pytest-noetic.xml"
