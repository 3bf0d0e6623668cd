#!/usr/bin/env bash
# Builds and runs the libFuzzer targets (fuzz/, docs/reliability.md).
#
#   scripts/fuzz.sh [TARGET|all] [SECONDS]   fuzz TARGET (or each in turn) for
#       SECONDS (default 60) from its corpus and the seeds (fuzz/seeds.py), then
#       merge what found new coverage into the minimised corpus fuzz/corpus/TARGET
#       and print executions, coverage and findings per target.
#   scripts/fuzz.sh --ci [SECONDS]           what CI runs: every target over its
#       committed corpus and its past findings (tests/data/fuzz/TARGET), then
#       SECONDS (default 3) of fuzzing each; the corpus is left as it is.
#
# Findings (crash-*, leak-*, oom-*, timeout-* files) are written to
# build/fuzz/findings/TARGET; each becomes a regression input in
# tests/data/fuzz/TARGET once fixed, replayed by FuzzInputs.* in the unit
# tests and by --ci here.
set -euo pipefail
cd "$(dirname "$0")/.."
ci=0
if [[ "${1:-}" == "--ci" ]]; then
  ci=1
  shift
  seconds=${1:-3}
  which=all
else
  which=${1:-all}
  seconds=${2:-60}
fi
targets=(raw nrrd nifti metaimage gmsh opendx pfm tf tf2d lighting_tf slicer_preset camera scene cli dicom)
if [[ "$which" != all ]]; then
  found=0
  for t in "${targets[@]}"; do [[ "$t" == "$which" ]] && found=1; done
  if [[ $found == 0 ]]; then
    echo "fuzz.sh: unknown target '$which' (one of: ${targets[*]}, all)" >&2
    exit 2
  fi
  targets=("$which")
fi

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$(nproc)"

bin=build/fuzz/fuzz
work=build/fuzz/work
findings=build/fuzz/findings
mkdir -p "$work" "$findings"
if [[ $ci == 0 ]]; then
  rm -rf build/fuzz/seeds
  python3 fuzz/seeds.py build/fuzz/seeds >/dev/null
fi

# Options for every run: 2 GiB of RSS (the targets refuse large arrays over
# 256 MiB themselves, fuzz/fuzz.h), 10 s per input, inputs up to 16 KiB
# (the seeds are cut to that), leaks reported.
common=(-rss_limit_mb=2048 -timeout=10 -max_len=16384 -print_final_stats=1)
# No symbolizer on the fly: GDCM's worker process (io/dicom/worker_process.h)
# ends with an ASan out-of-memory report whenever GDCM passes the worker's
# address-space limit, and symbolizing each cost a tenth of a second (the
# dicom target ran at 75 executions a second). A finding is symbolized when
# it is replayed (`build/fuzz/fuzz/fuzz_TARGET FILE`).
export ASAN_OPTIONS=${ASAN_OPTIONS:-symbolize=0}
status=0
printf '%-14s %12s %8s %8s %s\n' target executions cov ft findings
for t in "${targets[@]}"; do
  corpus=fuzz/corpus/$t
  mkdir -p "$corpus" "$findings/$t"
  # Dictionaries of the text formats (the JSON ones share one; the raw
  # sidecar's adds the separator of its data file).
  dict=()
  case $t in
    tf | tf2d | lighting_tf | camera | scene) dict=(-dict=fuzz/dict/json.dict) ;;
    raw)
      cat fuzz/dict/json.dict >"$work/raw.dict"
      grep '^sep=' fuzz/dict/nrrd.dict >>"$work/raw.dict"
      dict=(-dict="$work/raw.dict")
      ;;
    *) [[ -f fuzz/dict/$t.dict ]] && dict=(-dict="fuzz/dict/$t.dict") ;;
  esac
  log=$work/$t.log
  # (The dicom target ran in fork mode past GDCM's aborts until optivol's
  # framing check refused their files before GDCM reads them,
  # io/dicom/dicom_framing.h; it now runs like the others.)
  if [[ $ci == 1 ]]; then
    # Every committed input once (libFuzzer's start), then a few seconds of
    # mutation in a scratch folder (nothing is added to the corpus).
    rm -rf "$work/$t.ci" && mkdir -p "$work/$t.ci"
    past=()
    [[ -d tests/data/fuzz/$t ]] && past=("tests/data/fuzz/$t")
    "$bin/fuzz_$t" "${common[@]}" "${dict[@]}" -max_total_time="$seconds" \
      -artifact_prefix="$findings/$t/" "$work/$t.ci" "$corpus" "${past[@]}" >"$log" 2>&1 || {
      tail -40 "$log"
      status=1
    }
  else
    rm -rf "$work/$t" && mkdir -p "$work/$t"
    "$bin/fuzz_$t" "${common[@]}" "${dict[@]}" -max_total_time="$seconds" \
      -artifact_prefix="$findings/$t/" "$work/$t" "$corpus" "build/fuzz/seeds/$t" >"$log" 2>&1 || status=1
    # The minimised corpus: the old one and every input that found more.
    mkdir -p "$work/$t.merged"
    rm -rf "$work/$t.merged"/*
    "$bin/fuzz_$t" -merge=1 -rss_limit_mb=2048 -timeout=10 "$work/$t.merged" "$corpus" "$work/$t" \
      "build/fuzz/seeds/$t" >>"$log.merge" 2>&1 || true
    if [[ -n "$(ls -A "$work/$t.merged")" ]]; then
      rm -rf "$corpus" && mv "$work/$t.merged" "$corpus"
    fi
  fi
  execs=$(grep -h 'stat::number_of_executed_units' "$log" | awk '{s += $2} END {print s + 0}')
  cov=$(grep -ho 'cov: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  ft=$(grep -ho 'ft: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  nfind=$(find "$findings/$t" -type f | wc -l)
  printf '%-14s %12s %8s %8s %s\n' "$t" "$execs" "${cov:--}" "${ft:--}" "$nfind"
  if grep -q 'ERROR: libFuzzer\|SUMMARY: .*Sanitizer\|optivol fuzz:' "$log"; then
    grep -m3 'ERROR: libFuzzer\|SUMMARY: .*Sanitizer\|optivol fuzz:' "$log" >&2
    status=1
  fi
done
exit $status
