#!/usr/bin/env bash
# Builds the ROS interface packages in interfaces/ (tf2_msgs, control_msgs) with the rosidl
# generators from PyPI (requirements-interfaces.txt) and installs each into a Python
# environment's prefix, so that `import <package>.msg` works there with no environment
# variables at run time.
#   interfaces/build_interfaces.sh [PYTHON [PACKAGE...]]
#     PYTHON    default: .venv/bin/python
#     PACKAGE   default: every folder of interfaces/ with a package.xml
# Skips a package that is already importable, e.g. in a ROS 2 workspace where the system's
# package is used and must not be shadowed, or after an earlier run; rebuilds only a copy that
# an earlier run installed (its package.xml names this project's maintainer) and whose
# definitions changed since.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PYTHON="${1:-${HERE}/../.venv/bin/python}"
shift || true
if [ "$#" -gt 0 ]; then
    PACKAGES=("$@")
else
    PACKAGES=()
    for manifest in "${HERE}"/*/package.xml; do
        PACKAGES+=("$(basename "$(dirname "${manifest}")")")
    done
fi
# Absolute paths from here on (cmake runs elsewhere); sys.executable keeps a venv's own bin/python.
PYTHON="$("${PYTHON}" -c "import sys; print(sys.executable)")"
PREFIX="$("${PYTHON}" -c "import sys; print(sys.prefix)")"
# The wheels install an ament prefix into the environment's prefix; cmake and the generators
# find it there, and the generators run with this environment's Python.
export AMENT_PREFIX_PATH="${PREFIX}${AMENT_PREFIX_PATH:+:${AMENT_PREFIX_PATH}}"
export CMAKE_PREFIX_PATH="${PREFIX}${CMAKE_PREFIX_PATH:+:${CMAKE_PREFIX_PATH}}"
export PATH="${PREFIX}/bin:${PATH}"

# The folder the package's Python module is imported from, empty when it does not import.
module_dir() {
    "${PYTHON}" -c "import os, ${1}.msg; print(os.path.dirname(os.path.dirname(${1}.msg.__file__)))" 2>/dev/null || true
}

# True when this script installed the package into PREFIX (a system package is never rebuilt).
installed_by_us() {
    grep -qs "kinematic-control@example.com" "${PREFIX}/share/${1}/package.xml"
}

# True when PREFIX holds the package's interface definitions exactly as interfaces/<package> has them.
installed_is_current() {
    local package="$1" definition
    for definition in "${HERE}/${package}"/{msg,srv,action}/*; do
        [ -e "${definition}" ] || continue
        cmp -s "${definition}" "${PREFIX}/share/${package}/${definition#"${HERE}/${package}/"}" || return 1
    done
}

build() {
    local package="$1" build start
    build="$(mktemp -d "${TMPDIR:-/tmp}/${package}_build.XXXXXX")"
    start=${EPOCHREALTIME}
    if ! cmake -S "${HERE}/${package}" -B "${build}" \
        -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_INSTALL_PREFIX="${PREFIX}" \
        -DPython3_EXECUTABLE="${PYTHON}" \
        -DBUILD_TESTING=OFF >"${build}/configure.log" 2>&1; then
        cat "${build}/configure.log"; rm -rf "${build}"; return 1
    fi
    if ! cmake --build "${build}" --parallel "$(nproc)" >"${build}/build.log" 2>&1; then
        tail -50 "${build}/build.log"; rm -rf "${build}"; return 1
    fi
    if ! cmake --install "${build}" >"${build}/install.log" 2>&1; then
        cat "${build}/install.log"; rm -rf "${build}"; return 1
    fi
    rm -rf "${build}"
    if ! "${PYTHON}" -c "import ${package}.msg"; then
        echo "${package} was installed into ${PREFIX} but does not import"; return 1
    fi
    awk -v p="${package}" -v d="${PREFIX}" -v a="${start}" -v b="${EPOCHREALTIME}" \
        'BEGIN { printf "%s built and installed into %s in %.1f s\n", p, d, b - a }'
}

for package in "${PACKAGES[@]}"; do
    [ -f "${HERE}/${package}/package.xml" ] || { echo "no interface package ${HERE}/${package}"; exit 1; }
    found="$(module_dir "${package}")"
    if [ -n "${found}" ]; then
        if [[ "${found}" != "${PREFIX}"/* ]] || ! installed_by_us "${package}"; then
            echo "${package} already importable by ${PYTHON} (${found}); not building it"
            continue
        fi
        if installed_is_current "${package}"; then
            echo "${package} already built into ${PREFIX}; not building it"
            continue
        fi
        echo "${package} in ${PREFIX} differs from interfaces/${package}; rebuilding it"
    fi
    build "${package}"
done
