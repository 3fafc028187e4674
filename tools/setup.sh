#!/bin/bash
# Install what is missing (Debian 12's own ROS 1 packages, tools/apt-packages.txt), lay the
# catkin workspace (outside the clone, tools/ws_path.sh) and build it. Idempotent: quick when
# everything is already there.
set -eo pipefail
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
top="$(cd "$(dirname "$0")/.." && pwd)"
cd "$top"
pkg="$(sed -n 's:.*<name>\(.*\)</name>.*:\1:p' package.xml | head -1)"

# 1. Debian packages.
mapfile -t wanted < <(grep -v '^\s*#' tools/apt-packages.txt | sed '/^\s*$/d')
missing=()
for p in "${wanted[@]}"; do
  status="$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)"
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${#missing[@]} missing Debian package(s): ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# 2. The workspace (outside the package, see tools/ws_path.sh): src/<pkg> links to this clone.
ws="$(bash tools/ws_path.sh "$top")"
mkdir -p "$ws/src"
if [ ! -L "$ws/src/$pkg" ] || [ "$(readlink "$ws/src/$pkg")" != "$top" ]; then
  rm -rf "${ws:?}/src/$pkg"
  ln -s "$top" "$ws/src/$pkg"
fi
# Drop links left by a renamed package.
for link in "$ws"/src/*; do
  [ "$link" = "$ws/src/$pkg" ] || { [ -L "$link" ] && rm -f "$link"; } || true
done
# A workspace from before it moved out of the clone.
[ ! -d .ws/devel ] || rm -rf .ws

# 3. Build, when a build input changed since the last build.
stamp="$ws/devel/.lab3_built"
need_build=0
[ -f "$stamp" ] || need_build=1
if [ "$need_build" -eq 0 ]; then
  newer="$(find package.xml CMakeLists.txt setup.py msg scripts test -newer "$stamp" \
    \( -name '*.msg' -o -name package.xml -o -name CMakeLists.txt -o -name setup.py \
       -o -name '*.test' -o -path 'scripts/*' \) -print -quit)"
  [ -z "$newer" ] || need_build=1
  [ -d "$ws/devel/lib/python3/dist-packages/$pkg/msg" ] || need_build=1
  [ "$(cat "$stamp")" = "$top:$pkg" ] || need_build=1
fi
if [ "$need_build" -eq 1 ]; then
  echo "setup: building the catkin workspace in $ws"
  [ "$(cat "$stamp" 2>/dev/null)" = "$top:$pkg" ] || rm -rf "$ws/build" "$ws/devel"
  (cd "$ws" && PWD="$ws" catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 \
     -DCMAKE_BUILD_TYPE=Release > build.log 2>&1) || {
    tail -30 "$ws/build.log" >&2
    echo "setup: catkin_make failed; the whole log is $ws/build.log" >&2
    exit 1
  }
  echo "$top:$pkg" > "$stamp"
fi
echo "setup: workspace ready (source env.sh, or make shell)"
