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
# Groups (the files mutated, and the tests run against each mutant: the tests that exercise
# that module, so that a mutant costs one incremental build of subt-core and seconds of tests):
#   navigator   navigator.rs, navigator/*.rs           lib, navigator_* (8 files)
#   heading     heading.rs, heading/*.rs               lib, perception_scans, navigator_safety, navigator_loop, navigator_heading
#   perception  perception/*.rs                        lib, perception_*, prop_perception, navigator_planes, navigator_cloud, navigator_inputs
#   model       model.rs                               lib, ocp_gradient, sqp_anchors, navigator_loop
#   ocp         ocp.rs, ocp/*.rs                       lib, ocp_gradient, ocp_planes, sqp_anchors, sqp_planes, open_planes
#   open        solver/open.rs                         lib, solver_alloc, open_planes, open_anchors (the whole
#               active set with the independent evaluator: anchors_open in subt-cli)
#   sqp         solver/sqp/{driver,workspace}.rs       lib, sqp_anchors, sqp_planes, sqp_robust, sqp_alloc, sqp_outer
#               (the outer loop: the interior-point iteration, hard/soft switch, warm start;
#               `sqp-inner` mutates the Newton system's files: linear, linearize, newton, riccati)
# (all under crates/subt-core/src/).
#
# cargo-mutants copies the tree (13 MB without target/) to a temp dir per job and builds
# there; CARGO_TARGET_DIR points every build at one dedicated directory (target/mutants by
# default, never target/ itself) so dependencies are built once. The `mutants` profile of the
# workspace's Cargo.toml is used (subt-core at opt-level 1: its solver tests run in a second
# instead of ten; dependencies at 2): a mutant costs a few seconds of rebuild and tests.
# Results: target/mutants-out/<group>/mutants.out/{caught,missed,timeout,unviable}.txt.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

command -v cargo-mutants >/dev/null || {
    echo "cargo-mutants is not installed: cargo install cargo-mutants --locked" >&2
    exit 2
}
export CARGO_TARGET_DIR="${MUTANTS_TARGET_DIR:-$PWD/target/mutants}"
timeout_s="${MUTANTS_TIMEOUT_S:-60}"
jobs="${MUTANTS_JOBS:-1}"
out_root="${MUTANTS_OUT:-$PWD/target/mutants-out}"
# extra cargo-mutants arguments, e.g. `--iterate` to resume an interrupted group
read -r -a extra_args <<<"${MUTANTS_ARGS:-}"

src=crates/subt-core/src
files_of() {
    case "$1" in
        navigator) echo "$src/navigator.rs $src/navigator/*.rs" ;;
        heading) echo "$src/heading.rs $src/heading/*.rs" ;;
        perception) echo "$src/perception/*.rs" ;;
        model) echo "$src/model.rs" ;;
        ocp) echo "$src/ocp.rs $src/ocp/*.rs" ;;
        open) echo "$src/solver/open.rs" ;;
        sqp) echo "$src/solver/sqp/driver.rs $src/solver/sqp/workspace.rs" ;;
        sqp-inner) echo "$src/solver/sqp/linear.rs $src/solver/sqp/linearize.rs $src/solver/sqp/newton.rs $src/solver/sqp/riccati.rs" ;;
        *) return 1 ;;
    esac
}

tests_of() {
    local nav="--test navigator_safety --test navigator_loop --test navigator_heading"
    case "$1" in
        navigator) echo "--lib $nav --test navigator_cloud --test navigator_held_plan --test navigator_inputs --test navigator_planes" ;;
        heading) echo "--lib --test perception_scans $nav" ;;
        perception) echo "--lib --test perception_scans --test perception_no_alloc --test perception_cloud --test perception_planes --test prop_perception --test navigator_planes --test navigator_cloud --test navigator_inputs" ;;
        model) echo "--lib --test ocp_gradient --test sqp_anchors --test navigator_loop" ;;
        ocp) echo "--lib --test ocp_gradient --test ocp_planes --test sqp_anchors --test sqp_planes --test open_planes" ;;
        open) echo "--lib --test solver_alloc --test open_planes --test open_anchors" ;;
        sqp | sqp-inner) echo "--lib --test sqp_anchors --test sqp_planes --test sqp_robust --test sqp_alloc --test sqp_outer" ;;
    esac
}

groups=("$@")
[ ${#groups[@]} -gt 0 ] || groups=(navigator heading perception open model ocp sqp)
for g in "${groups[@]}"; do
    files=$(files_of "$g") || { echo "unknown group '$g'" >&2; exit 2; }
    file_args=()
    for f in $files; do [ -e "$f" ] && file_args+=(--file "$f"); done
    test_args=()
    # --cargo-arg, not --cargo-test-arg: the target selection then reaches the build
    # (`cargo test --no-run`) too, which otherwise builds every test target and example of
    # subt-core per mutant (30-odd binaries instead of the group's 5-9)
    for a in $(tests_of "$g"); do test_args+=("--cargo-arg=$a"); done
    mkdir -p "$out_root/$g"
    echo "== $g: $files (timeout ${timeout_s} s, ${jobs} job(s)) -> $out_root/$g/mutants.out" >&2
    # exit status 2 = some mutants missed, 3 = timeouts: reported, not fatal here
    nice cargo mutants --package subt-core "${file_args[@]}" --profile mutants --timeout "$timeout_s" --jobs "$jobs" \
        --output "$out_root/$g" "${test_args[@]}" "${extra_args[@]}" || true
    for kind in caught missed timeout unviable; do
        f="$out_root/$g/mutants.out/$kind.txt"
        printf '%s %s: %s\n' "$g" "$kind" "$( [ -f "$f" ] && wc -l <"$f" || echo 0)" >&2
    done
done
