#!/usr/bin/env bash
# valgrind memcheck of the FMU boundary (issue 6, item 3): 0 errors and 0 definitely/indirectly
# lost bytes required for
#   (a) the C host (tests/c_host/host.c, built against the FMU's generated header) on the
#       reference scenario (10 s at h = 1 ms),
#   (b) the dlopen/dlclose loop (tests/c_host/dlopen_loop.c): 25 (--full: 100) load/
#       instantiate/step/free/unload cycles in one process (valgrind rereads the library's
#       symbols at every dlopen, ~0.7 s a cycle), and the memory still in use at exit must be
#       the same after 1 cycle and after all (nothing accumulates, not even reachable memory),
#   (c) the misuse-matrix and serialized-state Rust test binaries of fmi/ (fmi/tests/misuse.rs,
#       fmi/tests/serialized.rs; each is run when it exists, and said so when it does not).
#
# usage: scripts/memcheck.sh [--full] [FMU]   (default FMU: target/fmu/HypersonicLPV.fmu, as
# built by `hyperlpv fmu`; scripts/test.sh runs the default, short version after building it)
# The valgrind summaries are printed and kept in target/memcheck/*.log.
set -euo pipefail
cd "$(dirname "$0")/.."

full=0
fmu=target/fmu/HypersonicLPV.fmu
for a in "$@"; do
    case "$a" in
        --full) full=1 ;;
        -h|--help) sed -n 2,17p "$0"; exit 0 ;;
        *) fmu="$a" ;;
    esac
done
command -v valgrind >/dev/null || { echo "memcheck: valgrind not installed (scripts/setup.sh)"; exit 1; }
[ -f "$fmu" ] || { echo "memcheck: $fmu missing: run \`hyperlpv fmu\` first"; exit 1; }

out=$PWD/target/memcheck
rm -rf "$out"
mkdir -p "$out/fmu"
python3 -c 'import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])' "$fmu" "$out/fmu"
so=$out/fmu/binaries/linux64/HypersonicLPV.so
uri=file://$out/fmu/resources
guid=$(grep -o 'guid="[^"]*"' "$out/fmu/modelDescription.xml" | head -n 1 | cut -d'"' -f2)
[ -n "$guid" ] || { echo "memcheck: no guid in modelDescription.xml"; exit 1; }

cflags=(-std=c99 -D_POSIX_C_SOURCE=200809L -O1 -g -Wall -Werror -I "$out/fmu/documentation")
cc "${cflags[@]}" -o "$out/host" tests/c_host/host.c -ldl
cc "${cflags[@]}" -o "$out/dlopen_loop" tests/c_host/dlopen_loop.c -ldl -lm

VG=(valgrind --tool=memcheck --error-exitcode=1 --leak-check=full
    --errors-for-leak-kinds=definite,indirect --show-leak-kinds=definite,indirect
    --num-callers=30)

failed=0
# run NAME CMD...: under valgrind; checks the exit code and the summary lines
run() {
    local name=$1
    shift
    local log=$out/$name.log
    local t0=$SECONDS rc=0
    "${VG[@]}" --log-file="$log" "$@" >"$out/$name.out" 2>&1 || rc=$?
    local errs defl indl
    errs=$(grep -o 'ERROR SUMMARY: [0-9,]* errors' "$log" | tail -n 1 || true)
    if grep -q 'All heap blocks were freed -- no leaks are possible' "$log"; then
        defl="definitely lost: 0 bytes (all heap blocks freed)"
        indl="indirectly lost: 0 bytes (all heap blocks freed)"
    else
        defl=$(grep -o 'definitely lost: [0-9,]* bytes in [0-9,]* blocks' "$log" | tail -n 1 || true)
        indl=$(grep -o 'indirectly lost: [0-9,]* bytes in [0-9,]* blocks' "$log" | tail -n 1 || true)
    fi
    echo "memcheck $name ($((SECONDS - t0)) s, exit $rc): ${errs:-no ERROR SUMMARY}; ${defl:-no leak summary}; ${indl:-}"
    if [ "$rc" -ne 0 ] || [ "$errs" != "ERROR SUMMARY: 0 errors" ] \
        || ! [[ "$defl" == "definitely lost: 0 bytes"* ]] || ! [[ "$indl" == "indirectly lost: 0 bytes"* ]]; then
        echo "memcheck $name FAILED: see $log and $out/$name.out"
        tail -n 40 "$log"
        tail -n 20 "$out/$name.out"
        failed=1
    fi
}

h=0.001 cycles=25
[ "$full" -eq 1 ] && cycles=100
run c_host "$out/host" "$so" "$uri" "$guid" "$h" quiet
grep -q '^ok$' "$out/c_host.out" || { echo "memcheck c_host: host did not finish ok"; failed=1; }
run dlopen_loop_1 "$out/dlopen_loop" "$so" "$uri" "$guid" 1
run dlopen_loop "$out/dlopen_loop" "$so" "$uri" "$guid" "$cycles"
grep -q "cycles $cycles ok" "$out/dlopen_loop.out" || { echo "memcheck dlopen_loop: loop did not finish ok"; failed=1; }
# nothing accumulates across load/unload cycles, not even still-reachable memory
in_use() { grep -o 'in use at exit: [0-9,]* bytes in [0-9,]* blocks' "$1" | tail -n 1; }
if [ "$(in_use "$out/dlopen_loop_1.log")" != "$(in_use "$out/dlopen_loop.log")" ]; then
    echo "memcheck dlopen_loop: memory in use at exit grows with the cycles:" \
        "1 cycle: $(in_use "$out/dlopen_loop_1.log"); $cycles cycles: $(in_use "$out/dlopen_loop.log")"
    failed=1
else
    echo "memcheck dlopen_loop: $(in_use "$out/dlopen_loop.log") after 1 and after $cycles cycles"
fi

# (c) the Rust test binaries of the boundary crate: --workspace, as scripts/test.sh builds them
# (`-p hyperlpv-fmi` alone would unify other features of hyperlpv and rebuild it)
for t in misuse serialized; do
    if [ ! -f "fmi/tests/$t.rs" ]; then
        echo "memcheck $t: fmi/tests/$t.rs does not exist yet: skipped"
        continue
    fi
    exe=$(cargo test --locked --release --workspace --test "$t" --no-run --message-format=json 2>/dev/null \
        | python3 -c 'import json, sys
for line in sys.stdin:
    try:
        m = json.loads(line)
    except ValueError:
        continue
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == sys.argv[1]:
        print(m["executable"])' "$t" | tail -n 1)
    [ -n "$exe" ] || { echo "memcheck $t: could not build the test binary"; failed=1; continue; }
    # one test thread: deterministic logs; the harness's own threads are not under test
    run "$t" "$exe" --test-threads=1
    grep -q 'test result: ok' "$out/$t.out" || { echo "memcheck $t: the tests did not pass under valgrind"; failed=1; }
done

if [ "$failed" -ne 0 ]; then
    echo "memcheck: FAILED"
    exit 1
fi
echo "memcheck: all runs clean (0 errors, 0 bytes definitely/indirectly lost)"
