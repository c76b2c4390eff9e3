#!/usr/bin/env bash
# One bounded libFuzzer run: run_fuzz.sh BUILD NAME SECONDS ARTIFACT_PREFIX
# Fuzzes build/fuzz_NAME for SECONDS from a scratch copy of tests/fuzz/corpus_NAME (the
# committed corpus stays as it is), with the scene dictionary for the scene harness. A crash
# input is written to ARTIFACT_PREFIX (tests/fuzz/reproducers_NAME/ under make fuzz, so that it
# is replayed by make test once committed). FUZZ_SEED: libFuzzer's seed (0 or unset: random).
# Ends with libFuzzer's exit code.
set -eu
B=$1; name=$2; seconds=$3; prefix=$4
work="$B/corpus_$name"
rm -rf "$work" && mkdir -p "$work" && cp tests/fuzz/corpus_"$name"/* "$work"/
dict=()
[ -f tests/fuzz/"$name".dict ] && dict=(-dict=tests/fuzz/"$name".dict)
maxlen=4096
[ "$name" = api ] && maxlen=256
exec "$B/fuzz_$name" -max_total_time="$seconds" -max_len="$maxlen" -timeout=30 -rss_limit_mb=2048 -seed="${FUZZ_SEED:-0}" \
  -print_final_stats=1 "${dict[@]}" -artifact_prefix="$prefix" "$work"
