#!/bin/sh
# The viseme-space proof's corpus on the virtual rig, built once per ctest
# run (fixture viseme_corpus) and read by viseme_proof_test: a training
# session of the first 11 Harvard sentences and a held-out session of 5
# others, both with the rig's ground truth tables; both registered to the
# training session's first 3D frame; a space trained mouth-weighted (with
# pictures and a .glb) and one plain. The sessions are removed at the end
# (2.5 GB); the registered files and truth tables stay.
# usage: make_viseme_corpus.sh ARTICULA_CLI SHARED_DIR OUT_DIR
set -eu
cli=$1
harvard=$2/data/speech/harvard.txt
out=$3
if [ ! -f "$harvard" ]; then
  echo "skipped: $harvard not found (the corpus needs the shared speech material)"
  exit 77
fi
rm -rf "$out"
mkdir -p "$out"
cd "$out"
head -n 11 "$harvard" > train.txt
sed -n '12,16p' "$harvard" > held.txt
start=$(date +%s)
"$cli" simulate --sentences train.txt --seconds 0 --seed 3 --ground-truth gt_train --truth-every 1000000 \
  -o train.mcap 2> simulate_train.log
"$cli" simulate --sentences held.txt --seconds 0 --seed 4 --ground-truth gt_held --truth-every 1000000 \
  -o held.mcap 2> simulate_held.log
"$cli" register train.mcap -o train_reg.mcap --quiet > register_train.txt
"$cli" register held.mcap --reference train.mcap:0 -o held_reg.mcap --quiet > register_held.txt
"$cli" train train.mcap --registered train_reg.mcap -o space.mcap --pictures pics --gltf space.glb \
  > train.txt.out 2> train.log
"$cli" train train.mcap --registered train_reg.mcap --weights none -o plain.mcap --quiet > train_plain.txt
rm -f train.mcap held.mcap
cat register_train.txt register_held.txt train.txt.out
echo "corpus built in $(( $(date +%s) - start )) s: $out"
