#!/usr/bin/env bash
# Rebuilds merge_low.net.xml and merge_high.net.xml from the plain files (the .net.xml are committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
for cls in low high; do
  netconvert --node-files merge.nod.xml --edge-files "merge_$cls.edg.xml" --connection-files merge.con.xml \
    --output-file "merge_$cls.net.xml" --no-turnarounds true --offset.disable-normalization true
done
