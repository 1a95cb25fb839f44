#!/usr/bin/env bash
# Instructions per two-channel velocity step (issue 12), counted by callgrind
# on the closed-loop harness of benches/harness/mod.rs: each configuration
# runs N and 2N steps and the difference over N is reported, so start-up
# (process, construction) drops out.
#
#   scripts/instructions.sh                 every configuration, N = 100000
#   N=20000 scripts/instructions.sh pi_f64  some configurations
#   PROFILE=1 scripts/instructions.sh adrc_zoh_f64
#                                           also keep the 2N profile in
#                                           target/callgrind/ and print
#                                           callgrind_annotate --inclusive=yes
#
# Instruction counts are stable on a noisy shared machine; wall time is
# measured by `cargo bench --bench baselines`.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${N:-100000}

if ! command -v valgrind >/dev/null 2>&1; then
    echo "valgrind not found: installing it with apt-get" >&2
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get install -y valgrind || { $SUDO apt-get update && $SUDO apt-get install -y valgrind; }
fi

# debug info for callgrind_annotate, from the environment so that the
# profile users build with stays as Cargo.toml says (it changes no code)
export CARGO_PROFILE_RELEASE_DEBUG=true
cargo build --quiet --release --example step_count
BIN=target/release/examples/step_count

if [ "$#" -gt 0 ]; then CONFIGS=("$@"); else mapfile -t CONFIGS < <("$BIN" list); fi

# total instructions of one run
count() {
    local out=$1 config=$2 steps=$3
    valgrind --tool=callgrind --callgrind-out-file="$out" "$BIN" "$config" "$steps" 2>&1 >/dev/null \
        | sed -n 's/.*Collected : *//p'
}

mkdir -p target/callgrind
printf '%-16s %14s %14s %12s\n' configuration "Ir(N=$N)" "Ir(2N)" "Ir/step"
declare -A PER_STEP
for config in "${CONFIGS[@]}"; do
    a=$(count /dev/null "$config" "$N")
    b=$(count "target/callgrind/$config.out" "$config" $((2 * N)))
    per=$(awk -v a="$a" -v b="$b" -v n="$N" 'BEGIN { printf "%.1f", (b - a) / n }')
    PER_STEP[$config]=$per
    printf '%-16s %14s %14s %12s\n' "$config" "$a" "$b" "$per"
done

if [ -n "${PER_STEP[pid_f64]:-}" ]; then
    echo
    echo "ratio of instructions per step to two pid 4 PI loops in f64 (${PER_STEP[pid_f64]}):"
    for config in "${CONFIGS[@]}"; do
        awk -v c="$config" -v x="${PER_STEP[$config]}" -v r="${PER_STEP[pid_f64]}" \
            'BEGIN { printf "  %-16s %.2fx\n", c, x / r }'
    done
fi

if [ "${PROFILE:-0}" = 1 ]; then
    for config in "${CONFIGS[@]}"; do
        echo
        echo "=== callgrind_annotate --inclusive=yes target/callgrind/$config.out ($((2 * N)) steps)"
        callgrind_annotate --inclusive=yes "target/callgrind/$config.out" | head -40
    done
fi
