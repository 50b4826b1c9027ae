#!/usr/bin/env bash
# Mutation testing of the control loop's modules with cargo-mutants (crates.io), before a
# release: every surviving mutant is a change to the loop that no test notices. Each one is
# then killed by a new test or listed in docs/mutation-testing.md with why it cannot matter.
#
#   cargo install cargo-mutants --locked       # once
#   tools/mutants.sh                           # every group below (hours on 2 cores)
#   tools/mutants.sh navigator heading         # some groups
#   MUTANTS_TIMEOUT_S=120 MUTANTS_JOBS=2 tools/mutants.sh open
#   MUTANTS_ARGS=--iterate tools/mutants.sh model   # resume: skip the mutants caught before
#
# Groups (the files mutated, and the tests run against each mutant: only the tests that
# exercise that module, so that a mutant costs one incremental build of subt-core and seconds
# of tests):
#   navigator   crates/subt-core/src/navigator.rs         lib, navigator_safety, navigator_loop
#   heading     crates/subt-core/src/heading.rs           lib, perception_scans, navigator_safety, navigator_loop
#   perception  crates/subt-core/src/perception/*.rs      lib, perception_scans, perception_no_alloc
#   model       crates/subt-core/src/model.rs             lib, ocp_gradient, sqp_anchors, navigator_loop
#   ocp         crates/subt-core/src/ocp.rs               lib, ocp_gradient, sqp_anchors
#   open        crates/subt-core/src/solver/open.rs       lib, solver_alloc (+ anchors_open in subt-cli)
#   sqp         crates/subt-core/src/solver/sqp/*.rs      lib, sqp_anchors, sqp_robust, sqp_alloc
#
# cargo-mutants copies the tree (13 MB without target/) to a temp dir per job and builds
# there; CARGO_TARGET_DIR points every build at one dedicated directory (target/mutants by
# default, never target/ itself) so dependencies are built once. The dev profile is used (the
# workspace builds dependencies at opt-level 2 there): a mutant's rebuild is subt-core alone.
# Results: target/mutants-out/<group>/mutants.out/{caught,missed,timeout,unviable}.txt.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

command -v cargo-mutants >/dev/null || {
    echo "cargo-mutants is not installed: cargo install cargo-mutants --locked" >&2
    exit 2
}
export CARGO_TARGET_DIR="${MUTANTS_TARGET_DIR:-$PWD/target/mutants}"
timeout_s="${MUTANTS_TIMEOUT_S:-300}"
jobs="${MUTANTS_JOBS:-1}"
out_root="${MUTANTS_OUT:-$PWD/target/mutants-out}"
# extra cargo-mutants arguments, e.g. `--iterate` to resume an interrupted group
read -r -a extra_args <<<"${MUTANTS_ARGS:-}"

files_of() {
    case "$1" in
        navigator) echo "crates/subt-core/src/navigator.rs" ;;
        heading) echo "crates/subt-core/src/heading.rs" ;;
        perception) echo "crates/subt-core/src/perception/*.rs" ;;
        model) echo "crates/subt-core/src/model.rs" ;;
        ocp) echo "crates/subt-core/src/ocp.rs" ;;
        open) echo "crates/subt-core/src/solver/open.rs" ;;
        sqp) echo "crates/subt-core/src/solver/sqp/*.rs" ;;
        *) return 1 ;;
    esac
}

tests_of() {
    case "$1" in
        navigator) echo "--lib --test navigator_safety --test navigator_loop" ;;
        heading) echo "--lib --test perception_scans --test navigator_safety --test navigator_loop" ;;
        perception) echo "--lib --test perception_scans --test perception_no_alloc" ;;
        model) echo "--lib --test ocp_gradient --test sqp_anchors --test navigator_loop" ;;
        ocp) echo "--lib --test ocp_gradient --test sqp_anchors" ;;
        open) echo "--lib --test solver_alloc" ;;
        sqp) echo "--lib --test sqp_anchors --test sqp_robust --test sqp_alloc" ;;
    esac
}

groups=("$@")
[ ${#groups[@]} -gt 0 ] || groups=(navigator heading perception open model ocp sqp)
for g in "${groups[@]}"; do
    file=$(files_of "$g") || { echo "unknown group '$g'" >&2; exit 2; }
    test_args=()
    for a in $(tests_of "$g"); do test_args+=("--cargo-test-arg=$a"); done
    mkdir -p "$out_root/$g"
    echo "== $g: $file (timeout ${timeout_s} s, ${jobs} job(s)) -> $out_root/$g/mutants.out" >&2
    # exit status 2 = some mutants missed, 3 = timeouts: reported, not fatal here
    nice cargo mutants --package subt-core --file "$file" --timeout "$timeout_s" --jobs "$jobs" \
        --output "$out_root/$g" "${test_args[@]}" "${extra_args[@]}" || true
    for kind in caught missed timeout unviable; do
        f="$out_root/$g/mutants.out/$kind.txt"
        printf '%s %s: %s\n' "$g" "$kind" "$( [ -f "$f" ] && wc -l <"$f" || echo 0)" >&2
    done
done
