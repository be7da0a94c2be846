#!/usr/bin/env bash
# The README's Ray check at full scale (issue 13): the league comparison of the Pen learning
# section (recent-C against PFSP, tuned recipe, sparse score reward, 1,228,800 steps, seeds
# 1-3) rerun on Ray, compared byte for byte with the CLI's runs.
#
#   bash experiments/ray/run.sh          (needs the Python venv with ray: bash .ci/test-py)
#
# 1. The CLI runs: experiments/pen/run.sh league into $RUNS (skipped when already there).
# 2. The same six runs as a Ray Tune sweep (python -m soccerlab.ray sweep), each trial a run
#    folder: its policy.slpol and evals.csv must equal the CLI run's.
# 3. league-pfsp-s1 once more with the Ray driver (2 rollout actors, the league and its Elo
#    table in the league actor, 20 rating games per snapshot): the same policy.slpol.
# Wall times go to $OUT/times.csv.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUNS=${RUNS:-runs/experiments/pen}
OUT=${OUT:-runs/experiments/ray}
PY=${PY:-target/py-venv/bin/python}
RUNS=$RUNS bash experiments/pen/run.sh league
mkdir -p "$OUT"
"$PY" - "$RUNS/league-pfsp-s1/config.json" "$OUT/base.json" <<'PYEOF'
import json, sys
c = json.load(open(sys.argv[1]))
del c["league"], c["seed"]
json.dump(c, open(sys.argv[2], "w"), indent=1)
PYEOF
# timed NAME CMD...: runs CMD and appends its wall time to $OUT/times.csv.
timed() {
  local name=$1 start; shift
  start=$(date +%s.%N)
  "$@"
  echo "$name,$(echo "$(date +%s.%N) - $start" | bc)" >> "$OUT/times.csv"
}
[ -f "$OUT/league-sweep/summary.md" ] || timed sweep "$PY" -m soccerlab.ray sweep \
    --base "$OUT/base.json" --grid league=recent,pfsp --seeds 1,2,3 --out "$OUT/league-sweep"
[ -f "$OUT/pfsp-s1-driver/ratings.csv" ] || timed driver "$PY" -m soccerlab.ray train \
    --config "$RUNS/league-pfsp-s1/config.json" --out "$OUT/pfsp-s1-driver" --actors 2 \
    --rating-games 20 --rating-pool-games 20 --force
for league in recent pfsp; do
  for s in 1 2 3; do
    for f in policy.slpol evals.csv; do
      cmp "$OUT/league-sweep/league=$league-seed=$s/$f" "$RUNS/league-$league-s$s/$f"
    done
  done
done
cmp "$OUT/pfsp-s1-driver/policy.slpol" "$RUNS/league-pfsp-s1/policy.slpol"
cmp "$OUT/pfsp-s1-driver/evals.csv" "$RUNS/league-pfsp-s1/evals.csv"
echo "every Ray run is the CLI's, byte for byte"
cat "$OUT/league-sweep/summary.md"
