#!/usr/bin/env bash
# Builds the native OMPL harness (benches/ompl_native/harness.cpp) against the system's
# OMPL (Debian/Ubuntu: `apt-get install libompl-dev`, OMPL 1.5.x) into
# target/ompl_native/harness. Nothing else in the repository needs OMPL: CI never runs
# this. Exit status 3 (with a one-line message) when OMPL or a C++ compiler is missing,
# so callers can skip the comparison cleanly.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
out="${1:-$repo/target/ompl_native/harness}"
cxx="${CXX:-g++}"
if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "ompl_native: skipped: no C++ compiler ($cxx) found" >&2
  exit 3
fi
if ! command -v pkg-config >/dev/null 2>&1 || ! pkg-config --exists ompl; then
  echo "ompl_native: skipped: OMPL not found by pkg-config (install libompl-dev)" >&2
  exit 3
fi
# Debian's ompl.pc carries a stray `-L_link_dirs-NOTFOUND` and absolute paths of Boost
# development symlinks that libompl-dev does not pull in; the harness calls only OMPL
# (libompl.so records its own Boost dependencies), so unusable entries are dropped.
libs=()
for f in $(pkg-config --libs ompl); do
  case "$f" in
    -L*NOTFOUND*) ;;
    /*) [[ -e "$f" ]] && libs+=("$f") ;;
    *) libs+=("$f") ;;
  esac
done
mkdir -p "$(dirname "$out")"
if [[ "$out" -nt "$here/harness.cpp" && "$out" -nt "$here/build.sh" ]]; then
  exit 0
fi
echo "building $out against OMPL $(pkg-config --modversion ompl)" >&2
# shellcheck disable=SC2046
"$cxx" -O2 -DNDEBUG -std=c++17 $(pkg-config --cflags ompl | sed 's/-std=c++14//') \
  "$here/harness.cpp" -o "$out.tmp" "${libs[@]}"
mv "$out.tmp" "$out"
