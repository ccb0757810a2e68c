#!/usr/bin/env bash
# clang-tidy (checks in .clang-tidy) over the library and tool sources, using
# the compile database of a configured build folder. Usage: scripts/tidy.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
[[ -f "$build/compile_commands.json" ]] || { echo "tidy: configure $build first (make build)" >&2; exit 2; }
mapfile -t files < <(git ls-files 'src/*.cpp' 'apps/*.cpp')
# -Wno-unknown-warning-option: GCC-only flags in the database (-Wno-restrict).
printf '%s\n' "${files[@]}" | xargs -P "$(nproc)" -n 4 \
  clang-tidy -p "$build" --quiet --extra-arg=-Wno-unknown-warning-option
