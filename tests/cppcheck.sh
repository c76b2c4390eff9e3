#!/usr/bin/env bash
# Static analysis of the headers' implementations with cppcheck; any finding fails.
set -u
command -v cppcheck >/dev/null 2>&1 || { echo "cppcheck not installed"; exit 0; }
out=$(cppcheck --std=c99 --enable=warning,portability,performance --inline-suppr --quiet \
      --error-exitcode=1 -DADAPTIVE_SHEET_IMPLEMENTATION -I. tests/impl.c 2>&1)
rc=$?
echo "$out"
exit $rc
