#!/usr/bin/env bash
# The NGSIM US-101 subset shipped in data/ (issue 19): it is where scripts/sim_to_real.sh looks by default,
# its README names provenance and licence, and it imports into the split the docs report (298 vehicles:
# 209 / 30 / 59 for --split 0.7,0.1,0.2 --split-seed 1, docs/results_real_data.md).
# Usage: test_shipped_data.sh IAPLAN_BINARY SOURCE_DIR SCRATCH_DIR
set -euo pipefail
iaplan="$1"
src="$2"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"
fail() { echo "FAIL: $*" >&2; exit 1; }
data="$src/data/ngsim-us101-subset"
[ -s "$data/us101_subset.csv.gz" ] || fail "$data/us101_subset.csv.gz is missing"
grep -qi "public domain" "$data/README.md" || fail "$data/README.md does not state the licence"
grep -q 'ngsim="$root/data/ngsim-us101-subset/us101_subset.csv.gz"' "$src/scripts/sim_to_real.sh" ||
  fail "scripts/sim_to_real.sh does not default to the shipped subset"
gunzip -c "$data/us101_subset.csv.gz" > "$scratch/us101.csv"
"$iaplan" import-ngsim --in "$scratch/us101.csv" --out "$scratch/all" --mode all --split 0.7,0.1,0.2 --split-seed 1 \
  2> "$scratch/import.log"
for expected in "train: 209 vehicles" "validation: 30 vehicles" "test: 59 vehicles"; do
  grep -q "$expected" "$scratch/import.log" || fail "import-ngsim: expected '$expected' in: $(cat "$scratch/import.log")"
done
echo "shipped data: ok"
