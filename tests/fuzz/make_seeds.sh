#!/usr/bin/env bash
# Writes the generated seeds of tests/fuzz/corpus/ (committed; rerun only to refresh them) with the Release
# binary: a short real episode log with its manifest and road.json, a small dataset, a tiny model file and
# two small NGSIM files. Hand-written seeds and crash reproducers in corpus/ are left alone.
# Usage: bash tests/fuzz/make_seeds.sh [path/to/iaplan]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
iaplan="${1:-$root/build/src/app/iaplan}"
corpus="$here/corpus"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# 1. A 10 s AV–HDV episode: its log, manifest.json (selector byte 0) and road.json (selector byte 1).
printf 'scenario:\n  sumocfg: %s/sumo_scenarios/highway3/highway_high.sumocfg\n  duration_s: 10\n' "$root" >"$tmp/c.yaml"
"$iaplan" simulate --config "$tmp/c.yaml" --out "$tmp/run" >/dev/null 2>&1
mkdir -p "$corpus"/{fuzz_episode_log,fuzz_run_files,fuzz_dataset,fuzz_model_file,fuzz_ngsim}
cp "$tmp/run/episodes/ep000000.csv" "$corpus/fuzz_episode_log/simulate_10s.csv"
{ printf '\x00'; cat "$tmp/run/manifest.json"; } >"$corpus/fuzz_run_files/manifest"
{ printf '\x01'; cat "$tmp/run/road.json"; } >"$corpus/fuzz_run_files/road"

# 2. A dataset of 6 records: 4-byte little-endian length of meta.json, meta.json, samples.f32.
"$iaplan" synthetic-dataset --out "$tmp/ds" --episodes 2 --duration 9 --stride 5 >/dev/null 2>&1
python3 - "$tmp/ds" "$corpus/fuzz_dataset/synthetic_6" <<'PY'
import struct, sys
meta = open(sys.argv[1] + "/meta.json", "rb").read()
samples = open(sys.argv[1] + "/samples.f32", "rb").read()
open(sys.argv[2], "wb").write(struct.pack("<I", len(meta)) + meta + samples)
PY

# 3. The smallest model the architecture ranges allow, trained for one epoch.
printf 'predictor:\n  model_dim: 4\n  attention_heads: 1\n  feedforward_dim: 4\n  decoder_hidden: 4\n  head_hidden: 4\n  gate_hidden: 1\ntraining:\n  batch_size: 8\n' >"$tmp/tiny.yaml"
"$iaplan" train --data "$tmp/ds" --out "$corpus/fuzz_model_file/tiny.pt" --config "$tmp/tiny.yaml" --epochs 1 >/dev/null 2>&1

# 4. NGSIM: vehicle 1 changes from lane 2 to lane 1 beside vehicle 2 (9 s), whitespace form; and the CSV
#    form with its header (1 s).
python3 - "$corpus/fuzz_ngsim" <<'PY'
import sys
out = sys.argv[1]
rows = []
for f in range(90):
    t = f * 0.1
    u = min(max((t - 3.0) / 3.0, 0.0), 1.0)
    x1 = 18.0 - 12.0 * (10 * u**3 - 15 * u**4 + 6 * u**5)
    rows.append((1, f + 1, 1118846979700 + f * 100, x1, 100.0 + 50.0 * t, 50.0, 1 if x1 < 12.0 else 2))
    rows.append((2, f + 1, 1118846979700 + f * 100, 6.0, 80.0 + 52.0 * t, 52.0, 1))
with open(out + "/lane_change.txt", "w") as w:
    for r in rows:
        w.write("%d %d 90 %d %.3f %.3f 6042000.1 2133000.2 15.0 6.0 2 %.2f 0.00 %d 0 0 0.00 0.00\n" % r)
with open(out + "/with_header.csv", "w") as w:
    w.write("Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,Global_X,Global_Y,v_length,v_Width,"
            "v_Class,v_Vel,v_Acc,Lane_ID,Preceding,Following,Space_Headway,Time_Headway,Location\n")
    for r in rows[:20]:
        w.write("%d,%d,90,%d,%.3f,%.3f,6042000.1,2133000.2,15.0,6.0,2,%.2f,0.00,%d,0,0,0.00,0.00,us-101\n" % r)
PY
ls -l "$corpus"/*/
