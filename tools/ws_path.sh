# Print the catkin workspace folder of this clone (sourced by setup.sh and env.sh, or run).
# It lies outside the package: rosrun searches the whole package folder for executables,
# and a workspace inside it (with its devel relays and the link back) makes every script
# "non-unique". One workspace per clone: its path carries a hash of the clone's path.
# LAB3_WS overrides it.
_lab3_ws_top="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
if [ -n "${LAB3_WS:-}" ]; then
  echo "$LAB3_WS"
else
  echo "${XDG_CACHE_HOME:-$HOME/.cache}/lab3_ws/$(basename "$_lab3_ws_top")-$(printf '%s' "$_lab3_ws_top" | sha1sum | cut -c1-10)"
fi
unset _lab3_ws_top
