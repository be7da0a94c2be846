#!/usr/bin/env bash
# The pitch pipeline reported in the README (issue 11): demonstrations -> IRL -> DDQN, DDQN_IRL
# and DQAAS per seed -> the paper's evaluation tables.
#
#   bash experiments/pitch/run.sh            # the whole pipeline (58 min on the loaded 2-core VM, README)
#   STEPS=4000 IRL_STEPS=2000 IRL_ITERS=2 SEEDS=1 bash experiments/pitch/run.sh   # a smoke run
#
# Every run is a soccerlab run folder under $RUNS (default runs/experiments/pitch); a finished
# run is skipped ($RUNS/done/NAME marks it), a killed one resumed, so the script can be rerun at
# will. The three methods get the same environment-step budget ($STEPS) and the same seeds;
# DDQN_IRL's weights come from the same seed's IRL run (whose own DDQN steps are extra, as in the
# paper). Wall-clock seconds of each run go to $RUNS/times.csv. $JOBS runs go at once (each is
# single-threaded). The evaluation writes $RUNS/eval/report.md.
set -euo pipefail
cd "$(dirname "$0")/../.."
S=${SOCCERLAB:-target/release/soccerlab}
RUNS=${RUNS:-runs/experiments/pitch}
STEPS=${STEPS:-50000}
IRL_STEPS=${IRL_STEPS:-25000}
IRL_ITERS=${IRL_ITERS:-3}
SEEDS=${SEEDS:-"1 2 3"}
JOBS=${JOBS:-2}
REPEATS=${REPEATS:-4}
export S RUNS STEPS IRL_STEPS IRL_ITERS
[ -x "$S" ] || cargo build --release -p soccerlab-cli
mkdir -p "$RUNS/done"

# timed NAME CMD...: runs CMD once (skipped when $RUNS/done/NAME exists), its time to times.csv.
timed() {
  local name=$1; shift
  [ -f "$RUNS/done/$name" ] && { echo "done: $name"; return; }
  local start end
  start=$(date +%s.%N)
  "$@"
  end=$(date +%s.%N)
  echo "$name,$(echo "$end - $start" | bc)" >> "$RUNS/times.csv"
  touch "$RUNS/done/$name"
  echo "finished: $name"
}

# train NAME ALGO SEED ARGS...: a `pitch train` run, resumed when a checkpoint exists.
train() {
  local name=$1 algo=$2 seed=$3; shift 3
  local dir=$RUNS/$name
  if [ -f "$dir/state.slrun" ]; then
    timed "$name" "$S" pitch train --algo "$algo" --out "$dir" --resume --steps "$STEPS" --seed "$seed"
  else
    timed "$name" "$S" pitch train --algo "$algo" --demos "$RUNS/demos/demos.sldm" --out "$dir" --force \
      --steps "$STEPS" --seed "$seed" "$@"
  fi
}

# job KIND SEED: one unit of work (the IRL chain, or one other run).
job() {
  local kind=$1 seed=$2
  case $kind in
    irl)
      local dir=$RUNS/irl-s$seed
      if [ -f "$dir/state.slrun" ]; then
        timed "irl-s$seed" "$S" pitch irl --out "$dir" --resume --demos "$RUNS/demos/demos.sldm" \
          --iterations "$IRL_ITERS" --steps "$IRL_STEPS" --seed "$seed"
      else
        timed "irl-s$seed" "$S" pitch irl --demos "$RUNS/demos/demos.sldm" --out "$dir" --force \
          --iterations "$IRL_ITERS" --steps "$IRL_STEPS" --seed "$seed"
      fi
      train "ddqn-irl-s$seed" ddqn-irl "$seed" --weights "$dir/weights.json" ;;
    ddqn) train "ddqn-s$seed" ddqn "$seed" ;;
    # The paper's lambda2 = 1 on the summed squares flattens the network (README): the mean
    # square, and the paper's sum beside it.
    dqaas) train "dqaas-s$seed" dqaas "$seed" --l2-mean ;;
    dqaas-sum) train "dqaas-sum-s$seed" dqaas "$seed" ;;
  esac
}
export -f job train timed

[ -f "$RUNS/done/demos" ] || { "$S" pitch demos --out "$RUNS/demos" --force > /dev/null; touch "$RUNS/done/demos"; }
for seed in $SEEDS; do for kind in irl ddqn dqaas dqaas-sum; do echo "$kind $seed"; done; done |
  xargs -P "$JOBS" -L 1 bash -c 'job "$@"' _

agents=()
paper_l2=()
irl=()
for seed in $SEEDS; do
  agents+=(--agent "DQAAS=$RUNS/dqaas-s$seed" --agent "DDQN=$RUNS/ddqn-s$seed" --agent "DDQN_IRL=$RUNS/ddqn-irl-s$seed")
  paper_l2+=(--agent "DQAAS-paper-L2=$RUNS/dqaas-sum-s$seed")
  irl+=(--irl "$RUNS/irl-s$seed")
done
start=$(date +%s.%N)
"$S" pitch eval --demos "$RUNS/demos/demos.sldm" "${agents[@]}" "${paper_l2[@]}" "${irl[@]}" --repeats "$REPEATS" \
  --out "$RUNS/eval" --force > /dev/null
echo "eval,$(echo "$(date +%s.%N) - $start" | bc)" >> "$RUNS/times.csv"
echo "wrote $RUNS/eval/report.md"
