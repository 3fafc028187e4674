# Source this file (bash) to get the package's sourced workspace:  source env.sh
# Puts /usr/bin first on PATH so that #!/usr/bin/env python3 finds Debian's python3 with ROS.
_lab3_top="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
_lab3_ws="$(bash "$_lab3_top/tools/ws_path.sh" "$_lab3_top")"
if [ ! -f "$_lab3_ws/devel/setup.bash" ]; then
  echo "env.sh: no workspace yet; run 'make setup' first" >&2
  unset _lab3_top _lab3_ws
  return 1 2>/dev/null || exit 1
fi
export PATH="/usr/bin:/bin:$PATH"
# Sourced from a function with no arguments: a plain `source` would hand setup.bash the
# caller's own arguments (tools/rosenv's command line), which it reads as its options.
_lab3_source_setup() {
  local setup_file="$1"
  shift
  # shellcheck disable=SC1090
  source "$setup_file"
}
_lab3_source_setup "$_lab3_ws/devel/setup.bash"
unset -f _lab3_source_setup
export PATH="/usr/bin:/bin:$PATH"
export LAB3_ROOT="$_lab3_top"
export LAB3_WS="$_lab3_ws"
unset _lab3_top _lab3_ws
