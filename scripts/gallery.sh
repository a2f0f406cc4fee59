#!/usr/bin/env bash
# The book's gallery (docs/guide/gallery.md, its pictures in docs/guide/gallery/): one learned greedy episode per task, drawn by `ftql eval
# --gif` and `--strip`, and episodes.csv, what each episode did. The CartPole policy is the
# committed zoo DQN (results/models/); every other task's is a Q table that `ftql run --algo ql
# --seed 1` learns in a second or two (FrozenLake8x8 with 20000 episodes: its default 3000 leave
# it at 0% success), so nothing but the pictures is committed. The episode drawn is the first of
# the policy's greedy evaluation (seed 0's stream, 100 episodes), whose success rate is beside it.
# Usage (from the repository's root): scripts/gallery.sh [OUT]   (default docs/guide/gallery)
# FTQL=path/to/ftql picks the binary (default: ftql on the PATH). tests/models.rs runs this into a
# temporary folder and compares every file with the committed one, byte for byte.
set -euo pipefail
out=${1:-docs/guide/gallery}
ftql=${FTQL:-ftql}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
echo "task,policy,success_rate,steps,return,ending,success" > "$tmp/episodes.csv"
# `ftql eval`'s success rate (in %) and its line "greedy episode 1 of seed S: N steps, return R,
# ENDING, SUCCESS -> ...", as a CSV row's last fields.
row() {
  sed -n -e 's/^  greedy evaluation .* success rate \([0-9.]*\)%$/\1,/p' \
    -e 's/^  greedy episode 1 of seed [0-9]*: \([0-9]*\) steps, return \([-0-9.]*\), \([a-z ]*\), \([a-z ]*\) -> .*/\1,\2,\3,\4/p' | tr -d '\n'
}
for env in mountaincar cartpole acrobot frozenlake frozenlake8x8 cliffwalking cliffwalkingslippery taxi; do
  if [ "$env" = cartpole ]; then
    policy=results/models/cartpole-dqn-zoo.safetensors
    args=(--model "$policy")
  else
    more=()
    [ "$env" = frozenlake8x8 ] && more=(--episodes 20000)
    "$ftql" run --env "$env" --algo ql --seed 1 "${more[@]}" --save-q "$tmp/$env.npy" > /dev/null
    policy="ftql run --env $env --algo ql --seed 1${more[*]:+ ${more[*]}}"
    args=(--q-file "$tmp/$env.npy" --env "$env")
  fi
  line=$("$ftql" eval "${args[@]}" --episodes 100 --gif "$out/$env.gif" --strip "$out/$env.png" | row)
  echo "$env,$policy,$line" >> "$tmp/episodes.csv"
done
mv "$tmp/episodes.csv" "$out/episodes.csv"
