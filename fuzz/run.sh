#!/usr/bin/env bash
# Runs the libFuzzer targets (fuzz/README.md); `./dev fuzz` builds the fuzz preset, then calls this.
#   fuzz/run.sh [TARGET|all] [SECONDS] [libFuzzer options...]
# TARGET: gltf, obj, cameras, gi_cell, gi_file, gi_manifest, exr, or all (default: each in turn). SECONDS per
# target (default 60; 0: no time limit, e.g. with -runs=1000000). Seeds: fuzz/corpus/TARGET and
# fuzz/regressions/TARGET (read only); new inputs go to build/fuzz/corpus/TARGET, crashes,
# timeouts, leaks, out-of-memory and slow inputs (> 1 s) to build/fuzz/findings/TARGET/, the
# log to build/fuzz/logs/TARGET.log. Prints each target's executions at the end.
set -uo pipefail
cd "$(dirname "$0")/.."
ALL=(gltf obj cameras gi_cell gi_file gi_manifest exr)
target=${1:-all}
seconds=${2:-60}
shift $(($# < 2 ? $# : 2))

dict_of() {
  case $1 in
    gltf | cameras) echo json ;;
    obj) echo obj ;;
    gi_cell | gi_file) echo gi ;;
    gi_manifest) echo manifest ;;
    exr) echo exr ;;
  esac
}

if [ "$target" = all ]; then
  targets=("${ALL[@]}")
elif [[ " ${ALL[*]} " == *" $target "* ]]; then
  targets=("$target")
else
  echo "unknown fuzz target \"$target\" (one of: ${ALL[*]}, all)" >&2
  exit 2
fi
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "SECONDS must be a whole number, got \"$seconds\"" >&2; exit 2; }

# The real scenes' small files (../shared, never committed) as extra seeds when they are there.
shared=${GLOAM_SHARED_DIR:-../shared}/scenes
shared_seeds() {  # TARGET -> prints the folder (possibly empty)
  local out=build/fuzz/shared-seeds/$1
  rm -rf "$out"
  mkdir -p "$out"
  if [ -d "$shared" ]; then
    case $1 in
      gltf) find "$shared" -maxdepth 2 \( -name '*.glb' -o -name '*.gltf' \) -size -2M -exec cp {} "$out/" \; ;;
      obj)
        for obj in $(find "$shared" -maxdepth 2 -name '*.obj' -size -2M); do
          mtl=$(sed -n 's/^mtllib \(.*\)$/\1/p' "$obj" | head -1)
          { sed 's/^mtllib .*/mtllib m.mtl/' "$obj"
            if [ -n "$mtl" ] && [ -f "$(dirname "$obj")/$mtl" ]; then printf '\n@@@\n'; cat "$(dirname "$obj")/$mtl"; fi
          } >"$out/$(basename "$obj")"
        done ;;
      cameras) for f in "$shared"/*/cameras.json; do [ -f "$f" ] && cp "$f" "$out/$(basename "$(dirname "$f")").json"; done ;;
    esac
  fi
  echo "$out"
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
summary=()
status=0
for t in "${targets[@]}"; do
  exe=build/fuzz/fuzz/gloam_fuzz_$t
  [ -x "$exe" ] || { echo "$exe is missing: ./dev fuzz builds it (cmake --build --preset fuzz)" >&2; exit 1; }
  corpus=build/fuzz/corpus/$t
  findings=build/fuzz/findings/$t
  log=build/fuzz/logs/$t.log
  mkdir -p "$corpus" "$findings" build/fuzz/logs
  before=$(find "$findings" -type f | wc -l)
  echo "== fuzz $t for ${seconds}s (log: $log)"
  # rss_limit_mb: far above Gloam's own budget (targets.h's kFuzzMemoryBudget, 256 MB) plus
  # ASan's overhead; a single allocation above it (malloc_limit_mb) is a finding.
  "$exe" -max_total_time="$seconds" -print_final_stats=1 -dict="fuzz/dict/$(dict_of "$t").dict" \
    -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 -report_slow_units=1 \
    -artifact_prefix="$findings/" "$@" "$corpus" "fuzz/corpus/$t" "fuzz/regressions/$t" "$(shared_seeds "$t")" 2>&1 | tee "$log" |
    grep -v -E '^#[0-9]+\s+(NEW|REDUCE|pulse)'
  rc=${PIPESTATUS[0]}  # the fuzzer's (no "|| true" here: it would reset PIPESTATUS; no set -e)
  # The larger of libFuzzer's final count and its last progress line: with -fork=N the final
  # stats are one job's, the progress lines the whole run's.
  execs=$( { grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$'
             grep -oE '^#[0-9]+' "$log" | tr -d '#'; } | sort -n | tail -1)
  after=$(find "$findings" -type f | wc -l)
  line="fuzz $t: ${execs:-?} executions, corpus $(find "$corpus" -type f | wc -l) new files, exit $rc, $((after - before)) new findings in $findings/"
  summary+=("$line")
  [ "$rc" -eq 0 ] || status=1
done
printf '%s\n' "${summary[@]}"
exit $status
