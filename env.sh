# Source this file (bash) to get the package's sourced workspace:  source env.sh
# Puts /usr/bin first on PATH so that #!/usr/bin/env python3 finds Debian's python3 with ROS.
_lab3_top="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ ! -f "$_lab3_top/.ws/devel/setup.bash" ]; then
  echo "env.sh: no workspace yet; run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
export PATH="/usr/bin:/bin:$PATH"
# shellcheck disable=SC1091
source "$_lab3_top/.ws/devel/setup.bash"
export PATH="/usr/bin:/bin:$PATH"
export LAB3_ROOT="$_lab3_top"
unset _lab3_top
