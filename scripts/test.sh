#!/usr/bin/env bash
# Builds and runs the whole test suite (the README's second command; .ci/run
# runs exactly this). Installs missing Debian packages and fetches the real
# test volumes first, so it works on a fresh Debian 12 machine and a clean clone.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/fetch-data.sh
jobs=$(nproc)
# Formatting is checked like any other test.
bash scripts/check-format.sh
cmake --preset release >/dev/null
# What the tests run (bench/ is built on its own: cmake --build --preset release).
cmake --build --preset release -j "$jobs" --target optivol optivol_unit_tests optivol_regression_tests \
  optivol_slow_tests optivol_cli_tests
ctest --preset release -j "$jobs"
# The unit tests again under AddressSanitizer + UndefinedBehaviorSanitizer,
# and the sanitized CLI on the catalogue of bad inputs (tests/data/bad,
# docs/reliability.md).
cmake --preset asan >/dev/null
cmake --build --preset asan -j "$jobs" --target optivol_unit_tests optivol optivol_cli_tests
ctest --preset asan -j "$jobs"
ctest --test-dir build/asan --output-on-failure -R '^Cli\.BadInputCatalogue$'
# Every fuzz target over its committed corpus and its findings, then a few
# seconds of fuzzing each (scripts/fuzz.sh; docs/reliability.md).
bash scripts/fuzz.sh --ci 3
# The renderer's threaded paths under ThreadSanitizer (plain threads, not TBB).
cmake --preset tsan >/dev/null
cmake --build --preset tsan -j "$jobs"
ctest --preset tsan -j "$jobs"
