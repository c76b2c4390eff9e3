#!/usr/bin/env bash
# Runs every test program and ends with one line "N passed, N failed" over all of them.
set -u
B=${1:-build}
passed=0; failed=0
check() { # name, command...
  local name=$1; shift
  if out=$("$@" 2>&1); then echo "ok   $name"; passed=$((passed+1))
  else echo "FAIL $name"; echo "$out" | tail -20; failed=$((failed+1)); fi
}
count_runner() { # name, binary: adds its own "N passed, N failed"
  local name=$1; shift
  local log; log=$(mktemp)
  "$@" 2>&1 | tee "$log"
  local line; line=$(grep -E '^[0-9]+ passed, [0-9]+ failed(, [0-9]+ skipped)?$' "$log" | tail -1)
  if [ -z "$line" ]; then echo "FAIL $name: no summary line (crashed?)"; failed=$((failed+1));
  else set -- $line; passed=$((passed+$1)); failed=$((failed+${3%,})); fi
  rm -f "$log"
}
check "header compiles and runs as C++" "$B/cpp_check"
for a in 0 1 2 3; do check "accumulation type ASH_ACCUM=$a" "$B/accum_$a"; done
check "float storage (ASH_REAL=float)" "$B/real_float"
if command -v clang-14 >/dev/null 2>&1; then
  check "header under clang-14 -Wall -Wextra -Wpedantic -Werror (C99 and C++)" bash -c "clang-14 -std=c99 -Wall -Wextra -Wpedantic -Werror -I. -DASH_USE_CCD -c tests/impl.c -o $B/impl_clang.o && clang++-14 -std=c++11 -Wall -Wextra -Wpedantic -Werror -I. tests/cpp_check.cpp -o $B/cpp_clang -lm && $B/cpp_clang"
fi
check "make install honours PREFIX and DESTDIR; pkg-config finds it" bash -c "rm -rf $B/inst && make -s install PREFIX=/usr DESTDIR=$B/inst && test -f $B/inst/usr/include/adaptive_sheet.h && PKG_CONFIG_SYSROOT_DIR=$B/inst PKG_CONFIG_PATH=$B/inst/usr/lib/pkgconfig pkg-config --cflags adaptive_sheet | grep -q include"
check "README embedding example" "$B/embed_example"
check "cppcheck on the core implementation: no findings" bash tests/cppcheck.sh
check "make bench, tiny run (every section; CSV, report and, with gnuplot, the plots)" bash -c "$B/bench --tiny --out $B/bench-tiny && test -s $B/bench-tiny/results.csv && test -s $B/bench-tiny/runs.csv && for s in Throughput 'Table 1' 'Speed against error' 'Resolution consistency' 'Peer scenes'; do grep -q \"## \$s\" $B/bench-tiny/report.md || exit 1; done && { ! command -v gnuplot >/dev/null || test -s $B/bench-tiny/sweep_cup.png; }"
count_runner "unit and physics tests" "$B/run_tests"
ASH_TEST_QUICK=1 count_runner "unit tests under ASan+UBSan" "$B/run_tests_san"
check "fuzz corpus and reproducers replayed under ASan+UBSan (gcc)" "$B/fuzz_api_replay" tests/fuzz/corpus_api tests/fuzz/reproducers_api
if command -v ${CLANG:-clang-14} >/dev/null 2>&1 && make -s --no-print-directory "$B/fuzz_api" >/dev/null 2>&1; then
  mkdir -p "$B/corpus_api" && cp tests/fuzz/corpus_api/* "$B/corpus_api/"
  check "libFuzzer API harness, ${ASH_FUZZ_SECONDS:-20} s" "$B/fuzz_api" -max_total_time=${ASH_FUZZ_SECONDS:-20} -max_len=256 -timeout=10 -artifact_prefix="$B/" "$B/corpus_api"
else
  echo "skip libFuzzer API harness: clang-14 with libFuzzer not available"
fi
check "renderer compiles and runs as C++" "$B/render_cpp_check"
count_runner "renderer tests" "$B/render_test"
count_runner "scene files, runner and malformed-file errors" "$B/scene_test"
[ -f tests/run_extra.sh ] && . tests/run_extra.sh
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
