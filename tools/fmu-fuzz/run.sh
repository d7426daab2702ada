#!/usr/bin/env bash
# The conformance and robustness run over every FMU in dist/.
#
#   run.sh build [--work DIR]     compile fmufuzz (plain and ASan+UBSan) and write the FMU specs
#   run.sh [--short] [--work DIR] a few seconds per library (what `make test` runs through pytest)
#   run.sh --long [--work DIR]    `make fuzz`: 10^6 fuzz sequences per library, valgrind over
#                                 10^4 cycles per FMU, 64 instances on 8 threads
#
# Environment: FUZZ_SEQUENCES (long run, per library, default 1000000), FUZZ_SHORT_SEQUENCES
# (short run, per library, default 4000: about 3 s under ASan), VALGRIND_CYCLES (default 100
# short / 10000 long), FUZZ_SEED (default 1), FUZZ_JOBS (default: the number of cores, at most 16).
# Prints one JSON line per check and a closing table; writes DIR/summary.json; exits
# non-zero if anything failed.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
mode=short
work="$root/target/fmu-fuzz"
while [ $# -gt 0 ]; do
    case "$1" in
        build) mode=build ;;
        --short) mode=short ;;
        --long) mode=long ;;
        --work) work="$2"; shift ;;
        *) echo "run.sh: unknown argument $1" >&2; exit 2 ;;
    esac
    shift
done
mkdir -p "$work/bin"
py="$root/.venv/bin/python"
[ -x "$py" ] || py=python3

# ---- build: the driver, plain (fast, for the long run) and with sanitizers
sources=("$here"/main.c "$here"/common.c "$here"/fuzz.c "$here"/oracle.c "$here"/values.c "$here"/ops_*.c "$here"/harness.c)
build() { # output, flags...
    local out="$1"; shift
    if [ ! -x "$out" ] || [ -n "$(find "$here" -name '*.[ch]' -newer "$out" -print -quit)" ]; then
        gcc -std=c11 -Wall -Wextra -Werror -g -I "$here/include" "$@" -o "$out.tmp.$$" "${sources[@]}" -ldl -lm -lpthread
        mv -f "$out.tmp.$$" "$out"
    fi
}
build "$work/bin/fmufuzz" -O2
build "$work/bin/fmufuzz-asan" -O1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined
build "$work/bin/fmufuzz-wrong-table" -O2 -DFMUFUZZ_SELFTEST_WRONG_TABLE

shopt -s nullglob
fmus=()
for f in "$root"/dist/*.fmu; do
    # a system packaged by fmu-pack system is fmpy's container around our blocks, not a block
    [ -e "$root/tools/systems/$(basename "$f" .fmu).json" ] || fmus+=("$f")
done
if [ ${#fmus[@]} -eq 0 ]; then
    echo "run.sh: no FMU in dist/ (run make fmus first)" >&2
    exit 1
fi
"$py" "$here/spec.py" "$work/specs" "${fmus[@]}"
[ "$mode" = build ] && exit 0

seed="${FUZZ_SEED:-1}"
jobs="${FUZZ_JOBS:-$(nproc)}"
[ "$jobs" -gt 16 ] && jobs=16
summary="$work/summary.json"
: > "$summary.tmp"
status=0
record() { # one JSON line from a check
    echo "$1" | tee -a "$summary.tmp"
}

while read -r library specs_line; do
    read -r -a specs <<< "$specs_line"
    echo "== $library: ${#specs[@]} FMU(s)" >&2
    if [ "$mode" = long ]; then
        out=$("$work/bin/fmufuzz" fuzz --seed "$seed" --count "${FUZZ_SEQUENCES:-1000000}" --jobs "$jobs" \
            --name "$library" "${specs[@]}") || status=1
        record "$out"
        out=$(ASAN_OPTIONS=detect_leaks=1 "$work/bin/fmufuzz-asan" fuzz --seed "$((seed + 1))" --seconds 60 \
            --jobs "$jobs" --name "$library/asan" "${specs[@]}") || status=1
        record "$out"
        cycles="${VALGRIND_CYCLES:-10000}"
    else
        out=$(ASAN_OPTIONS=detect_leaks=1 "$work/bin/fmufuzz-asan" fuzz --seed "$seed" \
            --count "${FUZZ_SHORT_SEQUENCES:-4000}" --name "$library" "${specs[@]}") || status=1
        record "$out"
        cycles="${VALGRIND_CYCLES:-100}"
    fi
    if command -v valgrind >/dev/null; then
        log="$work/valgrind-$library.log"
        if valgrind -q --leak-check=full --errors-for-leak-kinds=definite,indirect \
            --show-leak-kinds=definite,indirect --error-exitcode=99 --log-file="$log" \
            "$work/bin/fmufuzz" cycles --cycles "$cycles" "${specs[@]}" > "$work/cycles-$library.jsonl"; then
            record "{\"library\": \"$library\", \"valgrind\": \"clean\", \"cycles_per_fmu\": $cycles, \"fmus\": ${#specs[@]}}"
        else
            record "{\"library\": \"$library\", \"valgrind\": \"errors, see $log\", \"cycles_per_fmu\": $cycles}"
            status=1
        fi
    else
        echo "run.sh: valgrind is not installed (tools/scripts/install-deps.sh installs it)" >&2
        status=1
    fi
    while read -r line; do
        record "$line"
        case "$line" in *'"mismatches": 0,'*) ;; *) status=1 ;; esac
    done < <("$work/bin/fmufuzz" threads --instances 64 --threads 8 --steps 200 "${specs[@]}" || echo '{"threads": "failed"}')
done < "$work/specs/libraries.txt"

mv -f "$summary.tmp" "$summary"
"$py" - "$summary" <<'EOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
fuzz = [r for r in rows if "sequences" in r]
print(f"\n{'library':<16}{'sequences':>12}{'calls':>13}{'failures':>10}{'crashes':>9}{'hangs':>7}{'leaks':>7}{'fatal':>7}{'seconds':>9}")
for r in fuzz:
    print(f"{r['library']:<16}{r['sequences']:>12}{r['calls']:>13}{r['failures']:>10}{r['crashes']:>9}{r['hangs']:>7}{r['leaks']:>7}{r['fatal']:>7}{r['seconds']:>9.1f}")
print(f"{'total':<16}{sum(r['sequences'] for r in fuzz):>12}{sum(r['calls'] for r in fuzz):>13}"
      f"{sum(r['failures'] for r in fuzz):>10}{sum(r['crashes'] for r in fuzz):>9}{sum(r['hangs'] for r in fuzz):>7}")
vg = [r for r in rows if "valgrind" in r]
print("valgrind: " + ", ".join(f"{r['library']} {r['valgrind']} ({r['cycles_per_fmu']} cycles/FMU)" for r in vg))
th = [r for r in rows if r.get("mode") == "threads"]
print(f"threads: {len(th)} FMUs, 64 instances on 8 threads, mismatches {sum(r.get('mismatches', 1) for r in th)}")
EOF
exit $status
