#!/usr/bin/env bash
# Peer comparison on the slab (issue 6, item 3; outside CI): PySPH 1.0b2 against elpmp-bench,
# the same particles, kernel (M4, h = 1.2 dx), operator, dt and shear, from one run.
#
#   peer/pysph_slab.sh [--resolutions 60,120] [--steps 20] [--no-openmp]
#
# Creates peer/.venv (gitignored) with the pinned peer/requirements.txt on first use (needs
# python3 >= 3.11 with venv, gcc and network access to PyPI; PySPH builds from source, ~3 min),
# builds `elpmp-bench` in release, and prints per resolution and thread count: ms per step,
# pairs per step and pairs/s for both codes. PySPH's times are the median of the steps; ours
# the mean (what `bench` prints). Our whole ELPMP step (motion, cell list, pair pass, update)
# against PySPH's (motion, ghosts + NNPS update, conduction loop, update).
set -euo pipefail
cd "$(dirname "$0")/.."
RES=60,120
STEPS=20
OMP=1
while [ $# -gt 0 ]; do
    case "$1" in
        --resolutions) RES="$2"; shift 2 ;;
        --steps) STEPS="$2"; shift 2 ;;
        --no-openmp) OMP=0; shift ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
VENV=peer/.venv
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import pysph" 2>/dev/null; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q -r peer/requirements.txt
    # build PySPH against exactly these versions (no isolated build environment)
    "$VENV/bin/pip" install -q --no-build-isolation pysph==1.0b2
fi
PY="$VENV/bin/python"
cargo build -q --release
BIN=${CARGO_TARGET_DIR:-target}/release/elpmp-bench
CORES=$(nproc)
"$PY" -c "import pysph, compyle, Cython, numpy; print('PySPH', pysph.__version__, '| compyle', compyle.__version__, '| Cython', Cython.__version__, '| numpy', numpy.__version__)"
echo "elpmp-bench $(git rev-parse --short HEAD)$(git diff --quiet || echo '+dirty') | $(lscpu | sed -n 's/^Model name: *//p') | $CORES cores"
printf '%-12s %5s %8s %7s %10s %11s %12s %14s\n' code Nx particles threads ms/step pairs/step pairs/s pairs/s/core
for N in ${RES//,/ }; do
    for T in 1 "$CORES"; do
        line=$("$BIN" --threads "$T" bench slab --resolutions "$N" --scheme elpmp --steps "$STEPS" --out "$(mktemp -d)" | awk -v n="$N" '$1 == "elpmp" && $2 == n')
        read -r _ _ np _ ms pairs pps _ <<<"$line"
        printf '%-12s %5s %8s %7s %10.3f %11s %12.4e %14.4e\n' elpmp-bench "$N" "$np" "$T" "$ms" "$pairs" "$pps" "$(awk -v p="$pps" -v t="$T" 'BEGIN { print p / t }')"
        if [ "$T" = 1 ]; then
            j=$(OMP_NUM_THREADS=1 "$PY" peer/pysph_slab.py --nx "$N" --steps "$STEPS")
        elif [ "$OMP" = 1 ]; then
            j=$(OMP_NUM_THREADS="$T" "$PY" peer/pysph_slab.py --nx "$N" --steps "$STEPS" --openmp)
        else
            continue
        fi
        "$PY" - "$j" "$T" <<'EOF'
import json, sys
r = json.loads(sys.argv[1]); t = int(sys.argv[2])
print(f"{'pysph':<12} {r['nx']:>5} {r['particles']:>8} {t:>7} {r['ms_per_step']:>10.3f} {r['pairs_per_step']:>11} "
      f"{r['pairs_per_s']:>12.4e} {r['pairs_per_s'] / t:>14.4e}")
EOF
    done
done
echo "pairs: ordered (destination, source image) visits inside the support 2h, the particle itself"
echo "excluded; PySPH has no mirror images at the x walls, so it lists fewer pairs near them."
