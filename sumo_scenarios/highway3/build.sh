#!/usr/bin/env bash
# Rebuilds the networks from the plain node/edge files (the .net.xml files are committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
for name in low high; do
  netconvert --node-files highway.nod.xml --edge-files "highway_${name}.edg.xml" \
    --output-file "highway_${name}.net.xml" --no-turnarounds true --offset.disable-normalization true
done
