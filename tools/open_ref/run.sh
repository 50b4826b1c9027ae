#!/usr/bin/env bash
# Generates, builds and benches the OpEn (opengen) reference solvers of the shared anchors, in a
# scratch copy under <repo>/target/open-ref/ (shared/ is read-only in CI; nothing generated here
# is ever committed: target/ is gitignored).
#
#   tools/open_ref/run.sh [VARIANT ...]     default: mav_penalty_tight mav_alm_tight
#
# Variants: mav_penalty_default mav_penalty_tight mav_penalty_tight_f5 mav_alm_default mav_alm_tight
# Steps (each skipped when already done; re-running is cheap):
#   1. copy ${SUBT_SHARED:-<repo>/../shared}/anchors to target/open-ref/anchors (changed files only)
#   2. anchors/setup.sh there: venv with casadi 3.8.2 / opengen 0.11.0 from PyPI
#   3. open/gen.py for all five variants (generate only: the bench build compiles the generated crate anyway;
#      OPEN_REF_GEN_BUILD=1 lets gen.py build it too, as the anchors' README does)
#   4. cargo build the anchors' open/bench crate with --features VARIANT (its own target dir,
#      anchors/open/bench/target, which is where the bench's run.sh expects it); the binary is
#      kept as target/open-ref/bin/open_bench-VARIANT
#   5. run it over instances.json / instances_next.json: modes cold, next_cold, warm, warm_c;
#      writes anchors/open/bench/out/VARIANT.json (per instance), copied to
#      target/open-ref/out/VARIANT.json, which tools/bench_compare.py reads
#   6. `open_bench --merge`: the anchors' own summary of everything in out/, saved as
#      target/open-ref/summary.txt
#
# Environment: SUBT_SHARED (shared/ folder), OPEN_REF_DIR (default <repo>/target/open-ref),
# BENCH_ARGS (extra open_bench flags, e.g. "--only 11 --max-reps 1"; a run with BENCH_ARGS set is
# never taken for a complete one and is always redone), OPEN_REF_FORCE=1 (re-run the benches),
# OPEN_REF_NICE (default 10), PYTHON (for the venv).
# Runs under `nice`: the bench times are only as good as the machine is quiet; the bench records
# the load average before and after each variant.
set -euo pipefail

ALL_VARIANTS=(mav_penalty_default mav_penalty_tight mav_penalty_tight_f5 mav_alm_default mav_alm_tight)
DEFAULT_VARIANTS=(mav_penalty_tight mav_alm_tight)

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
SHARED="${SUBT_SHARED:-$REPO/../shared}"
SRC="$SHARED/anchors"
WORK="${OPEN_REF_DIR:-$REPO/target/open-ref}"
SCRATCH="$WORK/anchors"
NICE=(nice -n "${OPEN_REF_NICE:-10}")

log() { printf '[open-ref %s] %s\n' "$(date -u +%H:%M:%S)" "$*" >&2; }
die() { log "ERROR: $*"; exit 1; }

VARIANTS=("$@")
[ ${#VARIANTS[@]} -gt 0 ] || VARIANTS=("${DEFAULT_VARIANTS[@]}")
for v in "${VARIANTS[@]}"; do
  ok=0
  for a in "${ALL_VARIANTS[@]}"; do [ "$v" = "$a" ] && ok=1; done
  [ $ok = 1 ] || die "unknown variant '$v' (known: ${ALL_VARIANTS[*]})"
done

[ -d "$SRC" ] || die "no anchors at $SRC (set SUBT_SHARED to the shared/ folder)"
[ -f "$SRC/open/gen.py" ] && [ -f "$SRC/open/bench/Cargo.toml" ] || die "$SRC lacks open/gen.py or open/bench"
command -v cargo >/dev/null || die "cargo not found"
# generated code must never be committed: refuse to write into a tracked, not-ignored folder
mkdir -p "$WORK"
WORK="$(cd "$WORK" && pwd)"; SCRATCH="$WORK/anchors"
case "$WORK/" in
  "$REPO"/*)
    if git -C "$REPO" rev-parse --git-dir >/dev/null 2>&1; then
      git -C "$REPO" check-ignore -q "$WORK" || die "$WORK is not gitignored; refusing to generate code there"
    fi ;;
esac

# ---- 1. scratch copy (only files that changed; never touches the venv, build/, target/, out/) ----
log "anchors: $SRC -> $SCRATCH"
mkdir -p "$SCRATCH"
# files the steps below rewrite in the scratch copy: copied only when missing
KEEP_IF_PRESENT=("open/settings.json" "open/bench/Cargo.lock" "open_result.json")
WS_MARK="# added by subt tools/open_ref/run.sh (scratch copy only): not a member of the subt workspace"
(cd "$SRC" && find . -type f \
   -not -path './.venv/*' -not -path './open/build/*' -not -path './open/bench/target/*' \
   -not -path './open/bench/out/*' -not -path '*/__pycache__/*' -print0) |
while IFS= read -r -d '' f; do
  f="${f#./}"
  dst="$SCRATCH/$f"
  keep=0
  for k in "${KEEP_IF_PRESENT[@]}"; do [ "$f" = "$k" ] && keep=1; done
  if [ "$f" = open/bench/Cargo.toml ]; then
    # the scratch copy lies inside this repo's cargo workspace: give the bench crate its own
    # (empty) [workspace] so cargo does not take it for a member of <repo>/Cargo.toml
    want="$(cat "$SRC/$f"; printf '\n%s\n%s\n' "$WS_MARK" '[workspace]')"
    if [ -e "$dst" ] && [ "$(cat "$dst")" = "$want" ]; then continue; fi
    mkdir -p "$(dirname "$dst")"; rm -f "$dst"
    printf '%s\n' "$want" > "$dst"
    continue
  fi
  if [ -e "$dst" ] && { [ $keep = 1 ] || cmp -s "$SRC/$f" "$dst"; }; then continue; fi
  mkdir -p "$(dirname "$dst")"
  rm -f "$dst"
  cp -p "$SRC/$f" "$dst"   # keeps the mode (scripts stay executable) and mtime (no needless rebuilds)
  chmod u+w "$dst"
done
chmod -R u+w "$SCRATCH" 2>/dev/null || true

# ---- 2. venv -------------------------------------------------------------------------------------
PY="$SCRATCH/.venv/bin/python"
venv_ok() {
  [ -x "$PY" ] && "$PY" - <<'PYEOF' >/dev/null 2>&1
import importlib.metadata as m, sys
sys.exit(0 if (m.version("casadi"), m.version("opengen")) == ("3.8.2", "0.11.0") else 1)
PYEOF
}
if venv_ok; then
  log "venv: present ($PY)"
else
  log "venv: running setup.sh (pip, PyPI)"
  (cd "$SCRATCH" && ./setup.sh) || die "setup.sh failed"
  venv_ok || die "venv lacks casadi 3.8.2 / opengen 0.11.0 after setup.sh"
fi

# ---- 3. generate ---------------------------------------------------------------------------------
# The bench's Cargo.toml names all five generated crates as optional path dependencies, and cargo
# reads every path dependency's manifest even when its feature is off: so all five are generated
# (generation alone takes ~1 s each); only the requested variants are built and benched.
# a generated crate is current when the inputs of gen.py are unchanged (hash kept in a stamp)
inputs_hash() { (cd "$SCRATCH" && cat "$@" | sha256sum | cut -d' ' -f1); }
GEN_HASH="$(inputs_hash open/gen.py ocp_casadi.py ocp_eval.py requirements.txt)"
for v in "${ALL_VARIANTS[@]}"; do
  stamp="$SCRATCH/open/build/$v/.open-ref-generated"
  if [ -f "$SCRATCH/open/build/$v/Cargo.toml" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$GEN_HASH" ]; then
    log "gen $v: present"
    continue
  fi
  log "gen $v: opengen (a few minutes)"
  t0=$(date +%s)
  if [ "${OPEN_REF_GEN_BUILD:-0}" = 1 ]; then gen_only=0; else gen_only=1; fi
  (cd "$SCRATCH/open" && OPEN_GENERATE_ONLY=$gen_only CARGO_TARGET_DIR="$SCRATCH/open/build/target" \
     "${NICE[@]}" ../.venv/bin/python gen.py "$v") || die "gen.py $v failed"
  [ -f "$SCRATCH/open/build/$v/Cargo.toml" ] || die "gen.py $v wrote no open/build/$v/Cargo.toml"
  echo "$GEN_HASH" > "$stamp"
  log "gen $v: done in $(( $(date +%s) - t0 )) s"
done

# ---- 4./5. build and run the bench, one variant per binary -----------------------------------------
BENCH="$SCRATCH/open/bench"
export CARGO_TARGET_DIR="$BENCH/target"   # the bench's own target dir (its run.sh uses ./target)
mkdir -p "$WORK/bin" "$WORK/out"
for v in "${VARIANTS[@]}"; do
  bin="$WORK/bin/open_bench-$v"
  log "build bench $v"
  t0=$(date +%s)
  (cd "$BENCH" && "${NICE[@]}" cargo build --release --quiet --features "$v") || die "bench build ($v) failed"
  if ! cmp -s "$BENCH/target/release/open_bench" "$bin"; then
    cp -p "$BENCH/target/release/open_bench" "$bin"
    rm -f "$WORK/out/$v.json"   # a new binary: its old results are stale
  fi
  log "build bench $v: $(( $(date +%s) - t0 )) s"

  out="$BENCH/out/$v.json"
  complete="$WORK/out/$v.complete"
  # results are current for this binary and these instance/reference files
  RUN_HASH="$( (inputs_hash instances.json instances_next.json reference.json; sha256sum < "$bin") | sha256sum | cut -d' ' -f1)"
  if [ -z "${BENCH_ARGS:-}" ] && [ "${OPEN_REF_FORCE:-0}" != 1 ] && [ -f "$WORK/out/$v.json" ] \
     && [ "$(cat "$complete" 2>/dev/null)" = "$RUN_HASH" ]; then
    log "bench $v: results present ($WORK/out/$v.json)"
    continue
  fi
  rm -f "$complete"
  log "bench $v: running over all instances (cold, next_cold, warm, warm_c) ${BENCH_ARGS:+with $BENCH_ARGS}"
  log "bench $v: load average before: $(cat /proc/loadavg)"
  t0=$(date +%s)
  # shellcheck disable=SC2086
  (cd "$BENCH" && "${NICE[@]}" "$bin" ${BENCH_ARGS:-}) || die "bench $v failed"
  [ -f "$out" ] || die "bench $v wrote no $out"
  cp -p "$out" "$WORK/out/$v.json"
  if [ -z "${BENCH_ARGS:-}" ]; then echo "$RUN_HASH" > "$complete"; fi
  log "bench $v: done in $(( $(date +%s) - t0 )) s; load average after: $(cat /proc/loadavg)"
done

# ---- 6. the anchors' own summary of every variant in out/ ------------------------------------------
log "merge: open_bench --merge (the anchors' summary)"
(cd "$BENCH" && "${NICE[@]}" cargo build --release --quiet && ./target/release/open_bench --merge) \
  > "$WORK/summary.txt" 2> "$WORK/merge.log" || { cat "$WORK/merge.log" >&2; die "merge failed"; }
log "summary: $WORK/summary.txt; per-instance results: $WORK/out/<variant>.json"
