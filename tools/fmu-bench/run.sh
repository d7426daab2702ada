#!/usr/bin/env bash
# make bench: the cost of one communication step of every FMU in dist/,
# through the C ABI from a native harness, from Rust without the
# C ABI, as the block's physics alone, and from fmpy; the runtime's floor
# against a hand-written C FMU. Prints the table and writes
# docs/benchmarks.md. `make bench` builds dist/ first (make fmus).
#
# Environment: BENCH_ROUNDS (3), BENCH_REPS per round (3), BENCH_TARGET_MS
# per repetition (25), BENCH_FMPY_REPS (5), BENCH_RESULTS (a folder to keep
# the raw JSON lines in). About 70 s for 19 FMUs on 2 cores, plus about 3 s
# per further FMU.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
PY="$ROOT/.venv/bin/python"
ROUNDS=${BENCH_ROUNDS:-3}
REPS=${BENCH_REPS:-3}
TARGET_MS=${BENCH_TARGET_MS:-25}
FMPY_REPS=${BENCH_FMPY_REPS:-5}
TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
BENCH_DIR="$ROOT/tools/fmu-bench"

WORK=$(mktemp -d "${TMPDIR:-/tmp}/fmu-bench.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
RESULTS="$WORK/results"
mkdir -p "$RESULTS" "$WORK/floor/resources"
started=$(date +%s)
cut -d' ' -f1 /proc/loadavg > "$RESULTS/loadavg"

echo "fmu-bench: building the floor, the direct bench, the C harness and the C fixture" >&2
cargo build --quiet --release -p fmu-bench -p bench-floor
# The FMI 2.0 declarations are the fuzz driver's: one copy for both C tools.
FMI2_INCLUDE="$ROOT/tools/fmu-fuzz/include"
gcc -O2 -Wall -Wextra -I "$FMI2_INCLUDE" -rdynamic -o "$WORK/harness" "$BENCH_DIR/c/harness.c" -ldl -lm
gcc -O2 -Wall -Wextra -I "$FMI2_INCLUDE" -fPIC -shared -fvisibility=hidden -o "$WORK/passthrough_c.so" \
    "$BENCH_DIR/c/passthrough_fmu.c" -lm
gcc -O2 -Wall -Wextra -I "$FMI2_INCLUDE" -o "$WORK/same_checks" "$BENCH_DIR/c/same_checks.c" -ldl -lm

echo "fmu-bench: plans (from each FMU's modelDescription.xml)" >&2
"$TARGET_DIR/release/bench-plan" c-fixture "$WORK/passthrough_c.so" "$WORK/floor" > "$WORK/plan.tsv"
"$TARGET_DIR/release/bench-plan" floor "$TARGET_DIR/release/libbench_floor.so" "$WORK/floor" >> "$WORK/plan.tsv"
# The floor and the C fixture must make the same checks before they are compared.
"$WORK/same_checks" "$WORK/passthrough_c.so" "$(cut -f4 "$WORK/plan.tsv" | sed -n 1p)" "$WORK/floor/resources" >&2
"$WORK/same_checks" "$TARGET_DIR/release/libbench_floor.so" "$(cut -f4 "$WORK/plan.tsv" | sed -n 2p)" \
    "$WORK/floor/resources" >&2
shopt -s nullglob
fmus=()
for f in dist/*.fmu; do
    # a system packaged by fmu-pack system is fmpy's container around our blocks, not a block
    [ -e "tools/systems/$(basename "$f" .fmu).json" ] || fmus+=("$f")
done
"$PY" "$BENCH_DIR/plan.py" --unzip "$WORK/fmus" --out "$WORK/plan_dist.tsv" "${fmus[@]}"
cat "$WORK/plan_dist.tsv" >> "$WORK/plan.tsv"
echo "fmu-bench: $(grep -c . "$WORK/plan.tsv") binaries: the C fixture, the floor and ${#fmus[@]} FMUs" >&2

for round in $(seq 1 "$ROUNDS"); do
    echo "fmu-bench: round $round of $ROUNDS: C ABI, then direct Rust" >&2
    "$WORK/harness" --plan "$WORK/plan.tsv" --reps "$REPS" --target-ms "$TARGET_MS" >> "$RESULTS/c_abi.jsonl"
    "$TARGET_DIR/release/bench-direct" --plan "$WORK/plan.tsv" --reps "$REPS" --target-ms "$TARGET_MS" \
        >> "$RESULTS/rust.jsonl"
done

echo "fmu-bench: fmpy" >&2
"$PY" "$BENCH_DIR/fmpy_bench.py" --plan "$WORK/plan_dist.tsv" --reps "$FMPY_REPS" --target-ms "$TARGET_MS" \
    > "$RESULTS/fmpy.jsonl"

if command -v valgrind > /dev/null && command -v callgrind_annotate > /dev/null; then
    echo "fmu-bench: callgrind: instructions per step of the floor, the C fixture and the cheapest block" >&2
    for id in PassThroughC BenchPassThrough SpeedReducer; do
        awk -F'\t' -v id="$id" '$1 == id' "$WORK/plan.tsv" > "$WORK/plan_$id.tsv"
        # Collected only inside the three calls of the step loop.
        valgrind --tool=callgrind --callgrind-out-file="$WORK/callgrind.$id" \
            --toggle-collect=fmi2SetReal --toggle-collect=fmi2DoStep --toggle-collect=fmi2GetReal \
            "$WORK/harness" --plan "$WORK/plan_$id.tsv" --reps 1 --target-ms 2 \
            > "$RESULTS/callgrind_$id.json" 2> /dev/null
        callgrind_annotate --auto=no --inclusive=yes "$WORK/callgrind.$id" > "$RESULTS/callgrind_$id.inclusive" 2> /dev/null
        callgrind_annotate --auto=no --inclusive=no "$WORK/callgrind.$id" > "$RESULTS/callgrind_$id.exclusive" 2> /dev/null
    done
fi

cut -d' ' -f1 /proc/loadavg >> "$RESULTS/loadavg"
if [ -n "${BENCH_RESULTS:-}" ]; then
    mkdir -p "$BENCH_RESULTS" && cp "$RESULTS"/* "$BENCH_RESULTS"/
fi
mkdir -p docs
"$PY" "$BENCH_DIR/report.py" --results "$RESULTS" --out docs/benchmarks.md --seconds $(( $(date +%s) - started ))
echo "fmu-bench: wrote docs/benchmarks.md" >&2

# The demonstration vehicle's whole mission in the four masters,
# docs/system_benchmarks.md; BENCH_SYSTEM_STEPS=0.01 skips the 1 ms runs (about 20 min).
cargo build --quiet --release -p fmu-master
"$PY" "$BENCH_DIR/system_bench.py" --out docs/system_benchmarks.md
echo "fmu-bench: wrote docs/system_benchmarks.md" >&2
