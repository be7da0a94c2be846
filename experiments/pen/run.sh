#!/usr/bin/env bash
# The Pen Football learning experiments reported in the README (issue 10).
#
#   bash experiments/pen/run.sh [GROUP...]      # default: every group, in order
#
# Each run is a `soccerlab pen train` run folder under $RUNS (default runs/experiments/pen);
# a finished run is skipped, a killed one resumed, so the script can be rerun at will.
# Every method in a comparison gets the same environment-step budget ($STEPS) and the same seeds.
# Wall-clock seconds of each run are appended to $RUNS/times.csv (these depend on the machine's
# load, the results do not). Summaries: python3 experiments/pen/summarize.py $RUNS
set -euo pipefail
cd "$(dirname "$0")/../.."
S=${SOCCERLAB:-target/release/soccerlab}
RUNS=${RUNS:-runs/experiments/pen}
STEPS=${STEPS:-1228800}
SEEDS=${SEEDS:-"1 2 3"}
mkdir -p "$RUNS"
[ -x "$S" ] || cargo build --release -p soccerlab-cli

# run NAME ARGS...: one training run (skipped when finished, resumed when interrupted).
run() {
  local name=$1; shift
  local dir=$RUNS/$name
  if [ -f "$dir/report.md" ]; then echo "done: $name"; final "$name"; return; fi
  local start end
  start=$(date +%s.%N)
  if [ -f "$dir/state.slrun" ]; then
    "$S" pen train --out "$dir" --resume --quiet
  else
    "$S" pen train --out "$dir" --force --quiet --steps "$STEPS" --eval-every 10 "$@"
  fi
  end=$(date +%s.%N)
  echo "$name,$(echo "$end - $start" | bc)" >> "$RUNS/times.csv"
  echo "finished: $name"
  final "$name"
}

# final NAME: the final policy against atul in $FINAL_GAMES games per side and acting mode, from
# jittered kick-offs, cut at 500 ticks, on a seed no training evaluation used -> RUN/final.csv.
FINAL_GAMES=${FINAL_GAMES:-200}
final() {
  local dir=$RUNS/$1 preset
  [ -f "$dir/report.md" ] && [ ! -f "$dir/final.csv" ] || return 0
  preset=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["preset"])' "$dir/config.json")
  {
    echo "mode,side,games,wins,losses,draws"
    for mode in net sample; do
      for side in red blue; do
        local args out
        if [ $side = red ]; then args=(--red "$mode:$dir" --blue atul); else args=(--red atul --blue "$mode:$dir"); fi
        out=$("$S" pen match "${args[@]}" --games "$FINAL_GAMES" --jitter 1 --cap 500 --preset "$preset" --seed 1000 --quiet)
        python3 - "$mode" "$side" "$FINAL_GAMES" "$out" <<'PY'
import re, sys
mode, side, games, out = sys.argv[1:]
red, blue, draws = map(int, re.search(r"red wins (\d+), blue wins (\d+), draws (\d+)", out).groups())
wins, losses = (red, blue) if side == "red" else (blue, red)
print(f"{'greedy' if mode == 'net' else 'sampled'},{side},{games},{wins},{losses},{draws}")
PY
      done
    done
  } > "$dir/final.csv.tmp" && mv "$dir/final.csv.tmp" "$dir/final.csv"
}

group_tuned() {      # PPO from scratch against atul, the tuned recipe on the sparse score reward
  for s in 1 2 3 4 5; do run "ppo-tuned-s$s" --recipe tuned --reward score --seed "$s"; done
}
group_tuned_long() { # the same with twice the steps (the learning rate decays over the whole run)
  for s in 1 2 3 4 5; do STEPS=$((2 * STEPS)) run "ppo-tuned-long-s$s" --recipe tuned --reward score --seed "$s"; done
}
group_reference() {  # PPO with the reference's defaults (no tuning)
  for s in $SEEDS; do run "ppo-reference-s$s" --recipe reference --seed "$s"; done
}
group_reinforce() {  # REINFORCE as the reference ran it, same steps as PPO
  for s in $SEEDS; do run "reinforce-s$s" --recipe reference --algo reinforce --seed "$s"; done
}
group_reward() {     # the paper's shaped reward (the tuned recipe's own) against the sparse score reward
  for s in $SEEDS; do run "ppo-tuned-paper-s$s" --recipe tuned --reward paper --seed "$s"; done
}
group_league() {     # recent-C uniform against prioritized fictitious self-play
  for s in $SEEDS; do
    run "league-recent-s$s" --recipe tuned --league recent --seed "$s"
    run "league-pfsp-s$s" --recipe tuned --league pfsp --seed "$s"
  done
}

group_feudal() {     # the feudal manager/worker policy against the plain MLP (ppo-tuned-paper-s*: the same recipe, reward and steps)
  for s in $SEEDS; do run "feudal-tuned-paper-s$s" --recipe tuned --reward paper --policy feudal --seed "$s"; done
}

group_final() {      # final.csv for every finished run that lacks one
  for d in "$RUNS"/*/; do final "$(basename "$d")"; done
}

groups=${*:-"tuned reference reinforce reward league"}
for g in $groups; do "group_$g"; done
