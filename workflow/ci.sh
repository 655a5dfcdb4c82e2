#!/usr/bin/env bash
# The Snakemake workflow against one process: `study CASE` (default slab at Nx = 30, 60) in one
# process, then the same study through workflow/Snakefile with `--cores 2`; every file must be
# the same but for the timed fields (workflow/compare.py), and `check` must give the same
# verdicts. Prints both wall times. Needs target/release/elpmp-bench (cargo build --release).
#   bash workflow/ci.sh [CASE [RESOLUTIONS]]
set -euo pipefail
cd "$(dirname "$0")/.."
case="${1:-slab}"
resolutions="${2:-30,60}"
bin=target/release/elpmp-bench
bash workflow/setup.sh
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }
t0=$(now)
"$bin" study "$case" --resolutions "$resolutions" --out "$tmp/single" >/dev/null
t1=$(now)
workflow/.venv/bin/snakemake -s workflow/Snakefile --cores 2 --quiet all \
    --config case="$case" resolutions="$resolutions" parts="$tmp/parts" out="$tmp/merged" >"$tmp/snakemake.log" 2>&1 \
    || { cat "$tmp/snakemake.log" >&2; exit 1; }
t2=$(now)

python3 workflow/compare.py "$tmp/single" "$tmp/merged"
set +e
"$bin" check "$case" --from "$tmp/single" >"$tmp/check-single.txt"
rc_single=$?
"$bin" check "$case" --from "$tmp/merged" >"$tmp/check-merged.txt"
rc_merged=$?
set -e
if [ "$rc_single" -ne "$rc_merged" ] || ! cmp -s "$tmp/check-single.txt" "$tmp/check-merged.txt"; then
    echo "workflow: check verdicts differ (single exit $rc_single, merged exit $rc_merged)" >&2
    diff "$tmp/check-single.txt" "$tmp/check-merged.txt" >&2 || true
    exit 1
fi
jobs=$(ls "$tmp/parts" | wc -l)
echo "workflow: check verdicts the same (exit $rc_single)"
echo "workflow: $case at $resolutions: one process $(secs "$t0" "$t1") s; Snakemake, $jobs jobs on 2 cores, $(secs "$t1" "$t2") s"
