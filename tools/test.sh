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

# Sanitizer builds: only the targets labelled 'sanitize' (runtime, concurrency,
# parsers) are built and run, to keep CI within its time budget.
for san in thread address; do
  dir="$here/build-$san"
  "$here/tools/setup.sh" --build-dir "$dir" --type RelWithDebInfo --sanitize "$san" --no-build
  cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHULLCAP_SANITIZE="$san" \
    -DHULLCAP_BUILD_BENCHMARKS=OFF -DHULLCAP_WITH_EGL=OFF >/dev/null
  targets=$(cmake --build "$dir" --target help | sed -n 's/^\(test_[a-z_]*\): .*/\1/p' | grep -E "$(cat "$here/tests/sanitize.txt" | paste -sd'|')" || true)
  if [[ -n "$targets" ]]; then
    # shellcheck disable=SC2086
    cmake --build "$dir" -j"$jobs" --target $targets
    TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" \
    ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
      ctest --test-dir "$dir" --output-on-failure -j"$jobs" --timeout 900 -L sanitize
  fi
done
echo "all tests passed"
