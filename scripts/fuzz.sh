#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan) into ./build-fuzz, replays every kept
# input (fuzz/corpus/<reader>/ and fuzz/regressions/<reader>/), then fuzzes each reader for a while.
#
#   bash scripts/fuzz.sh                  # replay, then 20 s per reader (what CI runs)
#   bash scripts/fuzz.sh --seconds 600    # the 10-minute runs of docs/RELIABILITY.md
#   bash scripts/fuzz.sh --seconds 0      # replay only
#   bash scripts/fuzz.sh --merge ...      # afterwards, fold new coverage into fuzz/corpus/ (minimised)
#   bash scripts/fuzz.sh obj gltf         # only these readers (obj gltf json_scene estimate image)
#
# A crash, hang (an input taking over 10 s), leak, out-of-memory (over 2 GB) or sanitizer report stops
# with the reproducer under fuzz-out/crashes/<reader>/ and the end of the log. Keep that input as a
# regression: fix the reader, then add the file to fuzz/regressions/<reader>/.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=20
merge=0
readers=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --merge) merge=1; shift ;;
    obj|gltf|json_scene|estimate|image) readers+=("$1"); shift ;;
    *) echo "fuzz.sh: unknown argument '$1' (see the comment at the top of scripts/fuzz.sh)" >&2; exit 2 ;;
  esac
done
[ ${#readers[@]} -gt 0 ] || readers=(obj gltf json_scene estimate image)
case "$seconds" in ''|*[!0-9]*) echo "fuzz.sh: --seconds takes a whole number, not '$seconds'" >&2; exit 2 ;; esac

bash scripts/setup.sh
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCANDELA_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCANDELA_BUILD_TESTS=OFF -DCANDELA_BUILD_BENCH=OFF > build-fuzz.log 2>&1 || { cat build-fuzz.log; exit 1; }
cmake --build build-fuzz -j"$(nproc)" --target candela_fuzzers >> build-fuzz.log 2>&1 || { tail -n 60 build-fuzz.log; exit 1; }
echo "fuzz: built $(printf '%s ' "${readers[@]}")(log in build-fuzz.log)"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
common=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=65536)
mkdir -p fuzz-out

fail() {  # reader, log
  echo "fuzz: $1: FAILED; the end of $2:" >&2
  tail -n 40 "$2" >&2
  exit 1
}

for r in "${readers[@]}"; do
  exe="build-fuzz/fuzz/fuzz_$r"
  kept=("fuzz/corpus/$r")
  [ -d "fuzz/regressions/$r" ] && kept+=("fuzz/regressions/$r")
  log="fuzz-out/$r.log"
  mkdir -p "fuzz-out/crashes/$r"
  # Replay: every kept input, once.
  "$exe" "${common[@]}" -runs=0 -artifact_prefix="fuzz-out/crashes/$r/" "${kept[@]}" > "$log" 2>&1 || fail "$r" "$log"
  n=$(find "${kept[@]}" -type f | wc -l)
  echo "fuzz: $r: replayed $n kept inputs"
  [ "$seconds" -gt 0 ] || continue
  # Fuzz: grow a working corpus (fuzz-out/corpus/<reader>, seeded with the kept one) for $seconds.
  work="fuzz-out/corpus/$r"
  mkdir -p "$work"
  "$exe" "${common[@]}" -max_total_time="$seconds" -print_final_stats=1 -artifact_prefix="fuzz-out/crashes/$r/" \
    "$work" "${kept[@]}" >> "$log" 2>&1 || fail "$r" "$log"
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || echo "?")
  echo "fuzz: $r: ${seconds} s, $runs inputs, coverage $cov edges, no finding"
  if [ "$merge" -eq 1 ]; then
    "$exe" "${common[@]}" -merge=1 "fuzz/corpus/$r" "$work" >> "$log" 2>&1 || fail "$r" "$log"
    echo "fuzz: $r: fuzz/corpus/$r now holds $(find "fuzz/corpus/$r" -type f | wc -l) inputs"
  fi
done
