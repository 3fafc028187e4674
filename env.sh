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
# shellcheck disable=SC1091
source "$_lab3_ws/devel/setup.bash"
export PATH="/usr/bin:/bin:$PATH"
export LAB3_ROOT="$_lab3_top"
export LAB3_WS="$_lab3_ws"
unset _lab3_top _lab3_ws
