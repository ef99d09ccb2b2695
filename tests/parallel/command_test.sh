#!/bin/sh
# The `fibershear` command under mpiexec (CTest parallel.command.np2, docs/scaling.md "Running
# on several ranks"): a flow-only case on 2 ranks writes a serial run's files and prints its
# summary once; a case with fibers in the explicit coupling scheme (not distributed) is refused
# with exit status 2, one error line and nothing written; `fibershear sweep --ntasks 2` runs its points that way. Arguments: the fibershear executable, the source directory, then the mpiexec
# command with its flags and rank count.
set -u
export OMP_NUM_THREADS=1 # ranks x threads within the test machine's cores
exe=$1
src=$2
shift 2
dir=command-test-np2
rm -rf "$dir"
mkdir -p "$dir"
fail() {
    echo "FAILED: $1"
    for f in "$dir"/*.out "$dir"/*.err; do echo "--- $f"; cat "$f"; done
    exit 1
}

"$@" "$exe" run "$src/examples/startup.toml" --set time.strain=0.01 --set time.average_from=0 \
    --out "$dir/flow" > "$dir/flow.out" 2> "$dir/flow.err" || fail "the flow-only run on 2 ranks"
for f in config.toml log.txt timeseries.csv profile.csv summary.json \
    checkpoint/checkpoint_100.h5; do
    test -f "$dir/flow/$f" || fail "no $f"
done
test "$(grep -c '^fibershear run:' "$dir/flow.out")" -eq 1 || fail "the summary not printed once"
grep -q "MPI ranks: 2" "$dir/flow/log.txt" || fail "log.txt does not name the 2 ranks"
test "$(wc -l < "$dir/flow/timeseries.csv")" -eq 7 || fail "timeseries.csv has not 6 rows"

"$@" "$exe" run "$src/examples/two_fibers.toml" --set coupling.scheme=explicit --out "$dir/fibers" \
    > "$dir/fibers.out" 2> "$dir/fibers.err"
status=$?
test "$status" -eq 2 || fail "the explicit scheme on 2 ranks exited with $status, not 2"
grep -q "across ranks is not implemented" "$dir/fibers.err" || fail "no message"
test "$(grep -c '^error:' "$dir/fibers.err")" -eq 1 || fail "the error not reported once"
test ! -e "$dir/fibers" || fail "the refused run wrote $dir/fibers"
# fibershear sweep --ntasks 2: each point under mpiexec (as the sweep finds it on the PATH,
# with Open MPI's environment for root and for more ranks than cores), the same table as the
# points run on one rank, to round-off (the ranks add the wall stress in another order).
export OMPI_MCA_rmaps_base_oversubscribe=1
cat > "$dir/re.toml" <<'SWEEP'
[domain]
size = [1.0, 1.0, 1.0]
cells = [8, 8, 8]
[time]
dt = 0.002
strain = 0.2
[output]
every = 0.02
[fibers]
volume_fraction = 0.0
[sweep.values]
"flow.reynolds" = [0.1, 1.0]
SWEEP
"$exe" sweep "$dir/re.toml" --out "$dir/sweep1" > "$dir/sweep1.out" 2> "$dir/sweep1.err" ||
    fail "the sweep on one rank"
"$exe" sweep "$dir/re.toml" --out "$dir/sweep2" --ntasks 2 > "$dir/sweep2.out" \
    2> "$dir/sweep2.err" || fail "the sweep with --ntasks 2"
grep -q "MPI ranks: 2" "$dir/sweep2/point_000_flow.reynolds=0.1/log.txt" ||
    fail "the sweep's point did not run on 2 ranks"
awk -F, 'NR == FNR { for (i = 1; i <= NF; ++i) a[FNR, i] = $i; next }
         FNR > 1 { for (i = 1; i <= NF; ++i) {
             x = a[FNR, i] + 0; y = $i + 0; d = x - y; if (d < 0) d = -d
             m = x < 0 ? -x : x; if (m < 1e-300) m = 1
             if (d > 1e-12 * m) { print "column " i " row " FNR ": " a[FNR, i] " vs " $i; bad = 1 } } }
         END { exit bad }' "$dir/sweep1/sweep.csv" "$dir/sweep2/sweep.csv" > "$dir/compare.out" ||
    fail "sweep.csv on 2 ranks differs from one rank by more than 1e-12"
rm -rf "$dir"
echo "passed"
