#!/usr/bin/env bash
# The README's second command (and CI's): set up, build, and run the whole test suite.
#   bash scripts/test.sh              # Release build in build/, the whole suite
#   bash scripts/test.sh --sanitize   # ASan + UBSan build in build-asan/, the whole suite under it
# Further arguments go to ctest (e.g. -R Cli to run some tests only).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--sanitize" ]; then
  shift
  bash scripts/setup.sh
  # RelWithDebInfo keeps the suite's run time close to Release while the reports carry line numbers.
  # Warnings are not errors here: the instrumentation misleads GCC 12's flow analysis (false
  # -Wmaybe-uninitialized inside <regex> and <functional>); the Release build keeps the code warning-free.
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCANDELA_SANITIZE=ON -DCANDELA_BUILD_BENCH=OFF -DCANDELA_WERROR=OFF \
    > build-asan.log 2>&1 || { cat build-asan.log; exit 1; }
  cmake --build build-asan -j"$(nproc)" >> build-asan.log 2>&1 || { tail -n 60 build-asan.log; exit 1; }
  echo "build: sanitized build ok (log in build-asan.log)"
  # Any report fails its test: ASan aborts, UBSan halts (and -fno-sanitize-recover makes every UB
  # check fatal), LeakSanitizer fails a process that leaks
  # (tests/sanitizer.supp: fontconfig's caches).
  export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=0"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer.supp:print_suppressions=0"
  cd build-asan
  status=0
  ctest --output-on-failure -j2 --timeout 1500 -LE no-lsan "$@" || status=$?
  # Tests labelled no-lsan run Open MPI or SDL/X11 (see tests/CMakeLists.txt): ASan and UBSan only.
  ASAN_OPTIONS="${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0}" ctest --output-on-failure -j2 --timeout 1500 -L no-lsan "$@" || status=$?
  exit $status
fi
bash scripts/build.sh
cd build
ctest --output-on-failure -j2 --timeout 900 "$@"
