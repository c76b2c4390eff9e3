#!/usr/bin/env bash
# Runs every test program and ends with one line "N passed, N failed" over all of them.
# The programs are independent, so up to ASH_TEST_JOBS of them (default: the number of cores)
# run at once; each one's output is held back and printed whole, in the order below, so the
# log reads the same at any ASH_TEST_JOBS (ASH_TEST_JOBS=1 runs them one after another).
set -u
B=${1:-build}
passed=0; failed=0
jobs_max=${ASH_TEST_JOBS:-$(nproc 2>/dev/null || echo 2)}
case $jobs_max in ''|*[!0-9]*|0) jobs_max=1;; esac
T=$(mktemp -d "${TMPDIR:-/tmp}/ash_run_all.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
njobs=0    # jobs started; job i writes $T/i.out (what it prints), $T/i.res ("passed failed")
nshown=0   # jobs printed and counted, in order; $T/i.done appears when job i has ended
serial=0   # 1: each job is printed before the next one starts (tests/run_extra.sh)

# Prints and counts the ended jobs that are next in order.
show_ended() {
  local p f
  while [ "$nshown" -lt "$njobs" ] && [ -e "$T/$nshown.done" ]; do
    cat "$T/$nshown.out"
    if read -r p f < "$T/$nshown.res" 2>/dev/null; then passed=$((passed+p)); failed=$((failed+f))
    else echo "FAIL $(cat "$T/$nshown.name"): ended without a result"; failed=$((failed+1)); fi
    nshown=$((nshown+1))
  done
}
# Waits until fewer than `1 + $1` started jobs are still running (0: until all have ended).
wait_for_slot() {
  local i running
  while :; do
    running=0
    for ((i = nshown; i < njobs; i++)); do [ -e "$T/$i.done" ] || running=$((running+1)); done
    [ "$running" -le "$1" ] && return
    # wait -n returns when any job ends (the done file is written just before); where it is
    # missing or finds no job, poll
    wait -n 2>/dev/null || sleep 0.1
  done
}
# Starts "$@" (a body below and its arguments) as the next job, once a slot is free. A job runs
# in a subshell: it sees the variables of the moment it starts (ASH_TEST_QUICK=1 count_runner ...)
# and reports through its files only. The done file is written by an outer subshell, so a body
# that crashes still ends its job (as a failure, for want of a result).
start() { # name, body, arguments...
  wait_for_slot $((jobs_max - 1))
  local i=$njobs
  echo "$1" > "$T/$i.name"; shift
  res="$T/$i.res"
  ( ( "$@" ) > "$T/$i.out" 2>&1 < /dev/null; touch "$T/$i.done" ) &
  njobs=$((njobs+1))
  show_ended
  if [ "$serial" = 1 ]; then wait_for_slot 0; show_ended; fi
}

# --- job bodies: each writes "passed failed" to $res ---
check_body() { # name, command...
  local name=$1 out; shift
  if out=$("$@" 2>&1); then echo "ok   $name"; echo "1 0" > "$res"
  else echo "FAIL $name"; echo "$out" | tail -20; echo "0 1" > "$res"; fi
}
# A program of tests/runner.c (run_tests, run_implicit_cg, run_tests_san, render_test,
# scene_test): each of its tests counts, through the runner's "N passed, N failed" line.
runner_body() { # name, binary
  local name=$1; shift
  local log; log=$(mktemp "$T/runner.XXXXXX")
  "$@" 2>&1 | tee "$log"
  local line; line=$(grep -E '^[0-9]+ passed, [0-9]+ failed(, [0-9]+ skipped)?$' "$log" | tail -1)
  if [ -z "$line" ]; then echo "FAIL $name: no summary line (crashed?)"; echo "0 1" > "$res"
  else set -- $line; echo "$1 ${3%,}" > "$res"; fi
  rm -f "$log"
}
check() { start "$1" check_body "$@"; }
count_runner() { start "$1" runner_body "$@"; }

check "header compiles and runs as C++" "$B/cpp_check"
check "header as C++ with CHOLMOD: implicit Euler on a refined sheet" "$B/cpp_implicit_check"
for a in 0 1 2 3; do check "accumulation type ASH_ACCUM=$a (fast kernels = general gather)" "$B/accum_$a"; done
check "portable spring loop (ASH_NO_SIMD) = general gather" "$B/accum_nosimd"
check "float storage (ASH_REAL=float)" "$B/real_float"
if command -v clang-14 >/dev/null 2>&1; then
  check "header under clang-14 -Wall -Wextra -Wpedantic -Werror (C99 and C++)" bash -c "clang-14 -std=c99 -Wall -Wextra -Wpedantic -Werror -I. -DASH_USE_CCD -c tests/impl.c -o $B/impl_clang.o && clang++-14 -std=c++11 -Wall -Wextra -Wpedantic -Werror -I. tests/cpp_check.cpp -o $B/cpp_clang -lm && $B/cpp_clang"
fi
check "make install: headers and .pc files; C, C++, renderer and CCD/CHOLMOD programs built through pkg-config alone" bash tests/check_install.sh "$B"
check "README embedding example" "$B/embed_example"
check "C++ game loop: three sheets, a moving character, caller-owned buffers, budgets" "$B/game_loop"
check "cppcheck on the core implementation: no findings" bash tests/cppcheck.sh
check "make bench, tiny run (every section; CSV, report and, with gnuplot, the plots)" bash -c "$B/bench --tiny --out $B/bench-tiny && test -s $B/bench-tiny/results.csv && test -s $B/bench-tiny/runs.csv && for s in Throughput 'Table 1' 'Speed against error' 'Resolution consistency' 'Peer scenes' 'Speed-up at equal error'; do grep -q \"## \$s\" $B/bench-tiny/report.md || exit 1; done && { ! command -v gnuplot >/dev/null || test -s $B/bench-tiny/sweep_cup.png; }"
count_runner "unit and physics tests" "$B/run_tests"
ASH_TEST_QUICK=1 count_runner "implicit Euler without CHOLMOD (built-in CG), quick" "$B/run_implicit_cg"
ASH_TEST_QUICK=1 count_runner "unit tests under ASan+UBSan" "$B/run_tests_san"
# Fuzzing: every harness's committed corpus and crash reproducers replayed under gcc's ASan and
# UBSan, then (where clang-14 is present) a bounded libFuzzer run of each from its corpus.
for h in api scene obj; do
  check "fuzz $h: corpus and reproducers replayed under ASan+UBSan (gcc)" "$B/fuzz_${h}_replay" tests/fuzz/corpus_$h tests/fuzz/reproducers_$h
done
fuzz_seconds() { case $1 in obj) echo "${ASH_FUZZ_SECONDS_OBJ:-5}";; *) echo "${ASH_FUZZ_SECONDS:-10}";; esac; }
# Builds the harness (inside the job: the clang build is as long as the run) and runs it.
fuzz_body() { # harness
  local h=$1
  if command -v ${CLANG:-clang-14} >/dev/null 2>&1 && make -s --no-print-directory "$B/fuzz_$h" >/dev/null 2>&1; then
    # a crash input lands in $B/fuzz-$h-crash-*: move it to tests/fuzz/reproducers_$h/ with the fix.
    # A fixed seed (ASH_FUZZ_SEED, 0 = random) makes the run the same mutations on every machine:
    # a finding shows up in make fuzz, not as a test that fails at random.
    check_body "libFuzzer $h harness, $(fuzz_seconds $h) s, seed ${ASH_FUZZ_SEED:-1}, no crash" env FUZZ_SEED="${ASH_FUZZ_SEED:-1}" bash tests/fuzz/run_fuzz.sh "$B" $h "$(fuzz_seconds $h)" "$B/fuzz-$h-"
  else
    echo "skip libFuzzer $h harness: clang-14 with libFuzzer not available"; echo "0 0" > "$res"
  fi
}
for h in api scene obj; do start "libFuzzer $h harness" fuzz_body $h; done
# Determinism: the example scenes' final state hashes per accumulation type, each run twice.
for a in 0 1 2 3; do
  check "determinism: example scenes and reference runs, ASH_ACCUM=$a (table: tests/determinism_hashes.txt; regenerate: make determinism-hashes)" "$B/det_scenes_$a" tests/determinism_hashes.txt examples
done
check "renderer compiles and runs as C++" "$B/render_cpp_check"
count_runner "renderer tests" "$B/render_test"
count_runner "scene files, runner and malformed-file errors" "$B/scene_test"
check "README's scene file is examples/quickstart.ini byte for byte, and it renders" bash tests/check_readme_scene.sh "$B"
# An extension's checks run one at a time after all of the above, so that whatever it prints
# itself stays in place.
wait_for_slot 0; show_ended; serial=1
[ -f tests/run_extra.sh ] && . tests/run_extra.sh
wait_for_slot 0; show_ended
echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
