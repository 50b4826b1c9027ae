#!/usr/bin/env bash
# A short fuzz run of every cargo-fuzz target in fuzz/ (nightly), for CI: installs
# cargo-fuzz if missing, builds the targets once, runs each for FUZZ_SECONDS (default 15)
# from the committed seeds (fuzz/seeds/TARGET) plus the local corpus, and fails on the
# first crash (the input is left in fuzz/artifacts/TARGET/). Longer runs: README "Fuzzing".
#
#   tools/fuzz_ci.sh                 # every target, 15 s each
#   FUZZ_SECONDS=600 tools/fuzz_ci.sh loop_step mavlink
#   FUZZ_SEED=0 tools/fuzz_ci.sh     # libFuzzer's random seed (default 1: CI runs repeat their inputs)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../fuzz"
export CARGO_TERM_COLOR=never
seconds=${FUZZ_SECONDS:-15}
started=$(date +%s)

if ! rustup toolchain list | grep -q '^nightly'; then
  echo "fuzz_ci: the nightly toolchain is missing (rustup toolchain install nightly)" >&2
  exit 1
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
  cargo install cargo-fuzz --locked
fi

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cargo +nightly fuzz list)
fi

# No sanitizer: the code under test is safe Rust, and panics, overflow checks and debug
# assertions (on in cargo fuzz builds) are what the targets look for; builds and runs are
# much faster without ASan.
if [ $# -eq 0 ]; then
  cargo +nightly fuzz build -s none
else
  for t in "${targets[@]}"; do cargo +nightly fuzz build -s none "$t"; done
fi
built=$(date +%s)
echo "fuzz_ci: built ${#targets[@]} targets in $((built - started)) s"

failed=()
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t"
  seeds=()
  [ -d "seeds/$t" ] && seeds=("seeds/$t")
  if cargo +nightly fuzz run -s none "$t" "corpus/$t" "${seeds[@]}" -- \
      -seed="${FUZZ_SEED:-1}" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=32768 -print_final_stats=1 \
      > "/tmp/fuzz_ci_$t.log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "/tmp/fuzz_ci_$t.log" | grep -o '[0-9]*$' || echo '?')
    echo "fuzz_ci: $t ok ($runs runs in ${seconds} s)"
  else
    echo "fuzz_ci: $t FAILED, see fuzz/artifacts/$t/ and the log below" >&2
    tail -n 40 "/tmp/fuzz_ci_$t.log" >&2
    failed+=("$t")
  fi
done
echo "fuzz_ci: total $(( $(date +%s) - started )) s"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz_ci: failed: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} passed, 0 failed"
