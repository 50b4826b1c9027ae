#!/usr/bin/env bash
# One run, side by side: the project's solver (`subt bench`) and the OpEn solvers that opengen
# generates (tools/open_ref/run.sh), every answer re-checked with data/anchors/ocp_eval.py, merged
# into one markdown table (tools/bench_compare.py).
#
#   tools/bench_all.sh [OPEN_VARIANT ...]     default variants: those of tools/open_ref/run.sh
#
# Writes target/bench/subt.json, target/bench/table.md (and the OpEn scratch tree under
# target/open-ref/, see tools/open_ref/run.sh). Environment:
#   CARGO_TARGET_DIR   where `subt` is built (default <repo>/target)
#   SUBT_BENCH_ARGS    extra flags for `subt bench`
#   BENCH_NICE         niceness of both benches (default 10; the same for both, so that they compete
#                      for the CPU alike)
#   SKIP_SUBT=1 / SKIP_OPEN=1   leave out one side (the table then uses what is on disk)
#   OPEN_REUSE=1       keep OpEn bench results already on disk instead of re-running the benches
# Exit status: non-zero when a step failed; the table is still written from whatever exists.
set -uo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
OUT="$REPO/target/bench"
TARGET="${CARGO_TARGET_DIR:-$REPO/target}"
NICE_N="${BENCH_NICE:-10}"
mkdir -p "$OUT"
RUNLOG="$OUT/run-notes.md"
: > "$RUNLOG"
status=0
log() { printf '[bench-all %s] %s\n' "$(date -u +%H:%M:%S)" "$*" >&2; }
note() { printf -- '- %s\n' "$*" >> "$RUNLOG"; }
load() { cut -d' ' -f1-3 /proc/loadavg; }

VARIANTS=("$@")
if [ ${#VARIANTS[@]} -eq 0 ]; then VARIANTS=(mav_penalty_tight mav_alm_tight); fi

GIT_STATE="$(git -C "$REPO" rev-parse --short HEAD 2>/dev/null || echo unknown)"
if [ -n "$(git -C "$REPO" status --porcelain --untracked-files=no -- crates Cargo.toml Cargo.lock 2>/dev/null)" ]; then
  GIT_STATE="$GIT_STATE + uncommitted changes under crates/ or Cargo.*"
fi
note "subt built from the working tree at commit $GIT_STATE"
note "run started $(date -u +'%F %T') UTC on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //') ($(nproc) cores); niceness $NICE_N for both benches"

# ---- 1./2. subt ---------------------------------------------------------------------------------
if [ "${SKIP_SUBT:-0}" != 1 ]; then
  rm -f "$OUT/subt.json"   # never merge a stale file from an earlier run
  log "cargo build --release -p subt-cli (CARGO_TARGET_DIR=$TARGET)"
  if nice -n "$NICE_N" cargo build --release --quiet -p subt-cli; then
    l0="$(load)"; t0=$(date +%s)
    log "subt bench -> $OUT/subt.json"
    # shellcheck disable=SC2086
    if nice -n "$NICE_N" "$TARGET/release/subt" bench \
         --instances data/anchors/instances.json --next data/anchors/instances_next.json \
         --output "$OUT/subt.json" ${SUBT_BENCH_ARGS:-}; then
      note "subt bench: $(( $(date +%s) - t0 )) s, load average before $l0, after $(load)"
    else
      log "subt bench failed"; note "subt bench FAILED"; status=1
    fi
  else
    log "build of subt failed"; note "build of subt FAILED"; status=1
  fi
fi

# ---- 3. OpEn -------------------------------------------------------------------------------------
if [ "${SKIP_OPEN:-0}" != 1 ]; then
  l0="$(load)"; t0=$(date +%s)
  # the OpEn benches are re-run every time (generation and builds are reused), so that both sides
  # are measured in the same run, under the same load; OPEN_REUSE=1 keeps earlier OpEn results
  if OPEN_REF_FORCE="$([ "${OPEN_REUSE:-0}" = 1 ] && echo 0 || echo 1)" OPEN_REF_NICE="$NICE_N" \
       "$REPO/tools/open_ref/run.sh" "${VARIANTS[@]}"; then
    note "OpEn (tools/open_ref/run.sh ${VARIANTS[*]}): $(( $(date +%s) - t0 )) s incl. any generation/build, load average before $l0, after $(load)"
  else
    log "tools/open_ref/run.sh failed"; note "tools/open_ref/run.sh FAILED"; status=1
  fi
fi

# ---- 4. merge ------------------------------------------------------------------------------------
inputs=()
[ -f "$OUT/subt.json" ] && inputs+=("$OUT/subt.json")
for v in "${VARIANTS[@]}"; do
  f="$REPO/target/open-ref/out/$v.json"
  [ -f "$f" ] && inputs+=("$f")
done
if [ ${#inputs[@]} -eq 0 ]; then
  log "nothing to compare"; exit 1
fi
python3 "$REPO/tools/bench_compare.py" "${inputs[@]}" --failures --output "$OUT/table.md" || status=1
{ echo; echo "Run:"; cat "$RUNLOG"; } >> "$OUT/table.md"
log "table: $OUT/table.md"
exit $status
