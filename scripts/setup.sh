#!/usr/bin/env bash
# Sets up the Juggler workspace on a fresh machine, idempotently:
#   1. Debian packages for building the messages and headless rendering (when missing),
#   2. .venv with Python 3.12 and the pinned wheels of requirements.txt,
#   3. juggler_msgs built with CMake against the ROS 2 wheels and installed into .venv,
#   4. the five ament_python packages installed (editable) so the ament index lists them and
#      lib/<package>/<executable> exists as `ros2 run` expects.
# Each step records a stamp (a hash of its inputs) and is skipped when nothing changed.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
venv="$root/.venv"
stamps="$venv/.juggler-stamps"

say() { printf '[setup] %s\n' "$*"; }

# One set-up at a time (two `make test` in parallel would race on the build folder).
mkdir -p "$root/build"
exec 9>"$root/build/.setup.lock"
flock 9

hash_of() { cat "$@" | sha256sum | cut -d' ' -f1; }

# Stamp helpers: a step is done when its stamp file holds the hash of its inputs.
is_done() { [ -f "$stamps/$1" ] && [ "$(cat "$stamps/$1")" = "$2" ]; }
mark_done() { mkdir -p "$stamps"; echo "$2" > "$stamps/$1"; }

# --- 1. Debian packages ------------------------------------------------------------------
debs=(cmake make g++ libegl1 libegl-mesa0 libgl1-mesa-dri iproute2 nftables)
missing=()
for p in "${debs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing Debian packages: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# --- 2. Python 3.12 venv -----------------------------------------------------------------
find_python312() {
  local c
  for c in python3.12 "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.12*/bin/python3.12 \
           /root/.pyenv/versions/3.12*/bin/python3.12 /usr/bin/python3.12; do
    if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys; assert sys.version_info[:2] == (3, 12)' 2>/dev/null; then
      command -v "$c"; return 0
    fi
  done
  return 1
}
if [ ! -x "$venv/bin/python" ]; then
  if ! py=$(find_python312); then
    cat >&2 <<'MSG'
[setup] ERROR: Python 3.12 not found. The ROS 2 Jazzy wheels exist only for Python 3.12.
        Install it, then run this again:
          Ubuntu 24.04:  sudo apt-get install python3.12 python3.12-venv
          pyenv:         pyenv install 3.12   (found automatically under $(pyenv root)/versions)
MSG
    exit 1
  fi
  say "creating .venv with $py"
  "$py" -m venv "$venv"
fi

req_hash=$(hash_of requirements.txt)
if ! is_done requirements "$req_hash"; then
  say "installing pinned wheels (requirements.txt)"
  "$venv/bin/python" -m pip install -q --upgrade pip
  "$venv/bin/python" -m pip install -q -r requirements.txt
  mark_done requirements "$req_hash"
fi

# --- 3. juggler_msgs ---------------------------------------------------------------------
msgs_hash=$(cd juggler_msgs && find . -type f -not -path '*/__pycache__/*' | LC_ALL=C sort | xargs cat | sha256sum | cut -d' ' -f1)
if ! is_done juggler_msgs "$msgs_hash-$req_hash"; then
  say "building juggler_msgs against the ROS 2 wheels"
  build="$root/build/juggler_msgs"
  rm -rf "$build"; mkdir -p "$root/build"
  (
    export VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH"
    export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
    cmake -S juggler_msgs -B "$build" -DCMAKE_INSTALL_PREFIX="$venv" \
      -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF >"$root/build/juggler_msgs.cmake.log" 2>&1 \
      || { tail -30 "$root/build/juggler_msgs.cmake.log" >&2; exit 1; }
    cmake --build "$build" -j"$(nproc)" >"$root/build/juggler_msgs.build.log" 2>&1 \
      || { tail -30 "$root/build/juggler_msgs.build.log" >&2; exit 1; }
    cmake --install "$build" >"$root/build/juggler_msgs.install.log" 2>&1
  )
  mark_done juggler_msgs "$msgs_hash-$req_hash"
fi

# --- 4. ament_python packages ------------------------------------------------------------
pkgs=(juggler_description juggler_sim juggler_vision juggler_control juggler_bringup)
py_hash=$(cat "${pkgs[@]/%//setup.py}" "${pkgs[@]/%//setup.cfg}" "${pkgs[@]/%//package.xml}" \
          $(ls juggler_*/config/*.yaml juggler_description/juggler_description/config/*.yaml 2>/dev/null) | sha256sum | cut -d' ' -f1)
if ! is_done python_packages "$py_hash-$msgs_hash"; then
  say "installing ${pkgs[*]} (editable) into .venv"
  args=()
  for p in "${pkgs[@]}"; do args+=(-e "./$p"); done
  "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation "${args[@]}" \
    >"$root/build/python_packages.log" 2>&1 || { tail -30 "$root/build/python_packages.log" >&2; exit 1; }
  "$venv/bin/python" scripts/install_executables.py "${pkgs[@]}"
  mark_done python_packages "$py_hash-$msgs_hash"
fi
say "workspace ready (.venv)"
