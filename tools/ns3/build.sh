#!/usr/bin/env bash
# Build the ns-3 reference program against the C++ headers and shared libraries of the `ns3`
# wheel from PyPI (ns-3 3.44).
#
# Usage: tools/ns3/build.sh [PYTHON]
#   PYTHON: the interpreter of a venv where `pip install ns3` was run
#           (default: $NS3_PYTHON, else /tmp/ns3venv/bin/python).
# Output: tools/ns3/build/ns3-reference (override with NS3_BUILD_DIR).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
python="${1:-${NS3_PYTHON:-/tmp/ns3venv/bin/python}}"
build_dir="${NS3_BUILD_DIR:-$here/build}"

if ! "$python" -c 'import sys' 2>/dev/null; then
    echo "build.sh: no Python at '$python'; pass the venv's python where 'pip install ns3' ran" >&2
    exit 2
fi
# Locate the wheel's files without importing ns (the import itself starts cppyy, slow).
prefix="$("$python" - <<'PY'
import importlib.util, os, sys
spec = importlib.util.find_spec("ns3")
if spec is None or not spec.submodule_search_locations:
    sys.exit("package 'ns3' is not installed in this interpreter (pip install ns3)")
print(os.path.abspath(list(spec.submodule_search_locations)[0]))
PY
)"
inc="$prefix/include"
lib="$prefix/lib64"
[ -d "$lib" ] || lib="$prefix/lib"
if [ ! -f "$inc/ns3/wifi-module.h" ] || [ ! -f "$lib/libns3.44-wifi.so" ]; then
    echo "build.sh: $prefix does not hold ns-3 3.44 headers/libraries (include/ns3, libns3.44-*.so)" >&2
    exit 2
fi

mkdir -p "$build_dir"
cxx="${CXX:-g++}"
libs=()
for m in core network internet applications mobility propagation wifi stats energy spectrum \
         antenna traffic-control bridge; do
    libs+=("-lns3.44-$m")
done
# NS3_LOG_ENABLE / NS3_ASSERT_ENABLE / NS3_BUILD_PROFILE_RELEASE are the wheel's own definitions
# (lib64/cmake/ns3/ns3Targets.cmake, INTERFACE_COMPILE_DEFINITIONS): headers must see the
# same definitions as the compiled libraries, or some classes may differ in layout.
set -x
"$cxx" -std=c++20 -O2 \
    -DNS3_LOG_ENABLE -DNS3_ASSERT_ENABLE -DNS3_BUILD_PROFILE_RELEASE \
    -I"$inc" \
    "$here/ns3_reference.cc" \
    -o "$build_dir/ns3-reference" \
    -L"$lib" "${libs[@]}" -Wl,-rpath,"$lib" -lpthread
set +x
echo "built $build_dir/ns3-reference"
