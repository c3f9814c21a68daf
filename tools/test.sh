#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test: the full suite in
# Release, then the runtime / concurrency tests under ThreadSanitizer and
# AddressSanitizer+UBSan. Usage: tools/test.sh [--quick] (skip sanitizers)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
quick=0
[[ "${1:-}" == "--quick" ]] && quick=1
jobs="$(nproc)"

"$here/tools/setup.sh" --build-dir "$here/build"
ctest --test-dir "$here/build" --output-on-failure -j"$jobs" --timeout 600

[[ $quick -eq 1 ]] && exit 0

# Sanitizer builds: only the targets listed in tests/tsan.txt (concurrency)
# and tests/sanitize.txt (runtime, parsers, memory, tracker) are built and run,
# at -O1 with line tables only (-g1): a quarter of -O3 -g's compile time on
# the tracker's tests, which keeps CI within its time budget.
run_sanitized() {  # <thread|address> <list file>
  local san="$1" list="$2" dir="$here/build-$1"
  local targets
  targets=$(grep -v '^[[:space:]]*\(#\|$\)' "$list" | tr '\n' ' ')
  [[ -n "$targets" ]] || return 0
  cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHULLCAP_SANITIZE="$san" \
    -DHULLCAP_BUILD_BENCHMARKS=OFF -DHULLCAP_WITH_EGL=OFF "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
    >/dev/null
  # shellcheck disable=SC2086
  cmake --build "$dir" -j"$jobs" --target $targets
  local t exe
  for t in $targets; do
    exe=$(find "$dir/tests" -type f -name "$t" -perm -u+x | head -n 1)
    [[ -n "$exe" ]] || { echo "test.sh: $t was not built under $san" >&2; exit 1; }
    echo "== $san: $t"
    TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
    ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
      "$exe" --gtest_brief=1
  done
}
run_sanitized thread "$here/tests/tsan.txt"
run_sanitized address "$here/tests/sanitize.txt"
echo "all tests passed"
