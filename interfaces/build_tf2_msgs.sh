#!/usr/bin/env bash
# Builds interfaces/tf2_msgs (tf2_msgs/msg/TFMessage) with the rosidl generators from PyPI
# (requirements-interfaces.txt) and installs it into a Python environment's prefix, so that
# `import tf2_msgs.msg` works there with no environment variables at run time.
#   interfaces/build_tf2_msgs.sh [PYTHON]     (default: .venv/bin/python)
# Idempotent: does nothing when tf2_msgs is already importable, e.g. in a ROS 2 workspace
# where the system's tf2_msgs is used and must not be shadowed, or after an earlier build.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PYTHON="${1:-${HERE}/../.venv/bin/python}"
if "${PYTHON}" -c "import tf2_msgs.msg" >/dev/null 2>&1; then
    echo "tf2_msgs already importable by ${PYTHON}; not building it"
    exit 0
fi
# Absolute paths from here on (cmake runs elsewhere); sys.executable keeps a venv's own bin/python.
PYTHON="$("${PYTHON}" -c "import sys; print(sys.executable)")"
PREFIX="$("${PYTHON}" -c "import sys; print(sys.prefix)")"
BUILD="$(mktemp -d "${TMPDIR:-/tmp}/tf2_msgs_build.XXXXXX")"
trap 'rm -rf "${BUILD}"' EXIT
# The wheels install an ament prefix into the environment's prefix; cmake and the generators
# find it there, and the generators run with this environment's Python.
export AMENT_PREFIX_PATH="${PREFIX}${AMENT_PREFIX_PATH:+:${AMENT_PREFIX_PATH}}"
export CMAKE_PREFIX_PATH="${PREFIX}${CMAKE_PREFIX_PATH:+:${CMAKE_PREFIX_PATH}}"
export PATH="${PREFIX}/bin:${PATH}"
cmake -S "${HERE}/tf2_msgs" -B "${BUILD}" \
    -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="${PREFIX}" \
    -DPython3_EXECUTABLE="${PYTHON}" \
    -DBUILD_TESTING=OFF >"${BUILD}/configure.log" 2>&1 || { cat "${BUILD}/configure.log"; exit 1; }
cmake --build "${BUILD}" --parallel "$(nproc)" >"${BUILD}/build.log" 2>&1 || { tail -50 "${BUILD}/build.log"; exit 1; }
cmake --install "${BUILD}" >"${BUILD}/install.log" 2>&1 || { cat "${BUILD}/install.log"; exit 1; }
"${PYTHON}" -c "import tf2_msgs.msg" || { echo "tf2_msgs was installed into ${PREFIX} but does not import"; exit 1; }
echo "tf2_msgs built and installed into ${PREFIX}"
