#!/usr/bin/env bash
# Builds the release wheel (abi3: one wheel for CPython >= 3.9), installs it into a fresh
# virtual environment with nothing but its declared dependencies, and runs the three
# commands a user meets first, from outside the source tree.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/step.sh
. scripts/step.sh
ROOT=$PWD
PY=${PYTHON:-python3}
if [ -x .venv/bin/maturin ]; then MATURIN=.venv/bin/maturin; else
  "$PY" -m venv .venv && .venv/bin/pip install -q maturin && MATURIN=.venv/bin/maturin; fi
rm -rf dist
# The FMU binary, which the wheel ships ([tool.maturin] include).
step "FMU binary"
bash scripts/build_fmu.sh
step "maturin build --release"
"$MATURIN" build --release --out dist -q
ls -l dist
step "fresh venv, the wheel alone"
WORK=$(mktemp -d)
"$PY" -m venv "$WORK/venv"
"$WORK/venv/bin/python" -m pip install -q --upgrade pip
WHEEL=$(ls "$ROOT"/dist/*.whl)
# First the wheel alone: the controllers need nothing but numpy.
"$WORK/venv/bin/python" -m pip install -q "$WHEEL"
"$WORK/venv/bin/python" -c "import pmsm_fcs as pf, sys; d = pf.Controller(pf.MotorParams.paper()).decide(0, 1.5, 0.3, 418.9, 0, 2, 4); bad = [m for m in ('matplotlib', 'tqdm') if m in sys.modules]; assert not bad, bad; print('numpy only: decision', d.state)"
"$WORK/venv/bin/python" -m pip install -q "$WHEEL[report]"
cd "$WORK"
export MPLBACKEND=Agg
"$WORK/venv/bin/python" -c "import pmsm_fcs, sys; assert 'site-packages' in pmsm_fcs.__file__, pmsm_fcs.__file__; print('installed:', pmsm_fcs.__file__)"
step "pmsm-fcs --help"; "$WORK/venv/bin/pmsm-fcs" --help
step "pmsm-fcs bench --quick"; "$WORK/venv/bin/pmsm-fcs" bench --quick --json "$WORK/bench.json"
"$WORK/venv/bin/python" -c "import json, sys; d = json.load(open(sys.argv[1])); assert d['strategies'], d; print('bench.json:', len(d['strategies']), 'strategies')" "$WORK/bench.json"
step "pmsm-fcs reproduce --quick"; "$WORK/venv/bin/pmsm-fcs" reproduce --quick --out "$WORK/reproduce" --no-progress
test -s "$WORK/reproduce/report.md" && test -s "$WORK/reproduce/results.json"
step "pmsm-fcs simulate --motor ... --out run.csv --plot run.svg"
"$WORK/venv/bin/pmsm-fcs" simulate --motor "$ROOT/examples/motors/servo_2p2nm.toml" \
  --speed 0:1000,0.1:-1000 --load 0:0,0.05:1.5 --strategy im --horizon 2 \
  --out "$WORK/run.csv" --plot "$WORK/run.svg"
test -s "$WORK/run.json" && grep -q "<svg" "$WORK/run.svg"
"$WORK/venv/bin/python" -m pip install -q pandas
"$WORK/venv/bin/python" -c "import pandas as pd, sys; d = pd.read_csv(sys.argv[1]); assert d.columns[1] == 'i_d [A]' and len(d) == 6667, d.columns; print('run.csv:', d.shape)" "$WORK/run.csv"
step "pmsm-fcs export-fmu (from the wheel alone: its binary, no compiler)"
"$WORK/venv/bin/pmsm-fcs" export-fmu "$WORK/controller.fmu" --strategy sphere --horizon 5
"$WORK/venv/bin/python" -m pip install -q "fmpy>=0.3.20"
"$WORK/venv/bin/python" - "$WORK/controller.fmu" <<'PY'
import sys
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
problems = validate_fmu(sys.argv[1])
assert not problems, problems
r = simulate_fmu(sys.argv[1], stop_time=3e-3, step_size=30e-6, output_interval=30e-6,
                 input=None, start_values={"state0": 4}, output=["state", "cost"])
assert r["state"][0] == 4 and len(set(r["state"])) > 1, r["state"][:10]
print("FMU from the wheel: valid, stepped", len(r), "periods")
PY
echo "wheel check: OK"
