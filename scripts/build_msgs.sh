#!/usr/bin/env bash
# Builds the interface package msg_schemas/ (obstacle_forecaster_msgs) with colcon, ament_cmake and
# rosidl from the ROS 2 Jazzy wheels on PyPI, with no ROS install.
#
#   scripts/build_msgs.sh [OUT_DIR]        (default: target/rosidl)
#
# OUT_DIR/venv     a Python 3.11 venv with the pinned wheels (scripts/rosidl-requirements.txt): rclpy,
#                  Fast DDS, the message packages, ament_cmake, rosidl, cmake and colcon. The venv
#                  itself is the ROS prefix (AMENT_PREFIX_PATH / CMAKE_PREFIX_PATH).
# OUT_DIR/install  colcon's install space; the package's Python modules are in
#                  install/obstacle_forecaster_msgs/lib/python3.11/site-packages.
# OUT_DIR/build    colcon's build space; rosidl's type descriptions (with the RIHS01 hashes) are in
#                  build/obstacle_forecaster_msgs/rosidl_generator_type_description/.
# OUT_DIR/env.sh   `source` it to run rclpy with the generated messages (PYTHONPATH, LD_LIBRARY_PATH:
#                  the generated libraries carry no RPATH).
#
# Cached: the venv is rebuilt only when the requirements change, the package only when msg_schemas/,
# the requirements or this script change; concurrent calls are serialized by a lock. The last line
# printed is the path of env.sh. Exits non-zero on any failure, with the failing tool's output.
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$repo/target/rosidl}
mkdir -p "$out"
out=$(cd "$out" && pwd)
req=$repo/scripts/rosidl-requirements.txt
pkg=obstacle_forecaster_msgs

exec 9>"$out/.lock"
flock 9

py=${PYTHON:-python3}
"$py" -c 'import sys; assert sys.version_info[:2] == (3, 11), sys.version' 2>/dev/null || {
  echo "build_msgs: the ros-jazzy wheels are cp311; $py is $("$py" --version 2>&1) (set PYTHON=python3.11)" >&2
  exit 1
}

venv=$out/venv
venv_key=$(sha256sum "$req" | cut -d' ' -f1)
if [ "$(cat "$venv/.installed" 2>/dev/null || true)" != "$venv_key" ]; then
  echo "build_msgs: creating $venv" >&2
  rm -rf "$venv"
  "$py" -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"
  # The wheels were built under /opt/python/cp311-cp311: their rosidl_generator_py CMake exports
  # name that interpreter's include directory and numpy's, which CMake refuses as non-existent.
  inc=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  npinc=$("$venv/bin/python" -c 'import numpy; print(numpy.get_include())')
  [ -f "$inc/Python.h" ] || { echo "build_msgs: no Python.h in $inc (install the Python headers)" >&2; exit 1; }
  grep -rlZ --include='export_*__rosidl_generator_pyExport.cmake' /opt/python/cp311-cp311 "$venv/share" |
    xargs -0 -r sed -i \
      -e "s#/opt/python/cp311-cp311/include/python3.11#$inc#g" \
      -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$npinc#g"
  if grep -rq --include='*.cmake' /opt/python/cp311-cp311 "$venv/share"; then
    echo "build_msgs: paths under /opt/python/cp311-cp311 left in the wheels' CMake files:" >&2
    grep -rn --include='*.cmake' /opt/python/cp311-cp311 "$venv/share" >&2
    exit 1
  fi
  echo "$venv_key" >"$venv/.installed"
fi

build_key=$( (echo "$venv_key"; sha256sum <"$0"; cd "$repo/msg_schemas" && find CMakeLists.txt package.xml msg -type f | LC_ALL=C sort | xargs sha256sum) | sha256sum | cut -d' ' -f1)
install=$out/install/$pkg
if [ "$(cat "$out/.built" 2>/dev/null || true)" != "$build_key" ]; then
  echo "build_msgs: building $pkg in $out" >&2
  rm -rf "$out/ws" "$out/build" "$out/install" "$out/log" "$out/.built"
  mkdir -p "$out/ws"
  cp -r "$repo/msg_schemas" "$out/ws/$pkg"
  (
    cd "$out"
    export PATH=$venv/bin:$PATH AMENT_PREFIX_PATH=$venv CMAKE_PREFIX_PATH=$venv MAKEFLAGS=-j${BUILD_JOBS:-2}
    unset PYTHONPATH
    if ! colcon --log-base "$out/log" build --base-paths ws --build-base build --install-base install \
        --event-handlers console_direct- --cmake-args -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF >"$out/colcon.log" 2>&1; then
      echo "build_msgs: colcon build failed; $out/colcon.log and $out/log/latest_build/$pkg/:" >&2
      tail -n 60 "$out/colcon.log" >&2
      tail -n 60 "$out/log/latest_build/$pkg/stdout_stderr.log" >&2 2>/dev/null || true
      exit 1
    fi
  )
  cat >"$out/env.sh" <<EOF
# Environment to run rclpy with obstacle_forecaster_msgs (written by scripts/build_msgs.sh).
export PATH="$venv/bin:\$PATH"
export AMENT_PREFIX_PATH="$install:$venv"
export PYTHONPATH="$install/lib/python3.11/site-packages\${PYTHONPATH:+:\$PYTHONPATH}"
export LD_LIBRARY_PATH="$install/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
EOF
  # The generated type imports with the environment above, or the build is not done.
  (
    . "$out/env.sh"
    "$venv/bin/python" -c "from $pkg.msg import ObstacleForecast, ObstacleForecastArray, ForecastDebug; ObstacleForecast()"
  ) || { echo "build_msgs: the generated Python messages do not import" >&2; exit 1; }
  echo "$build_key" >"$out/.built"
fi
echo "build_msgs: $pkg installed in $install (python: $venv/bin/python)" >&2
echo "$out/env.sh"
