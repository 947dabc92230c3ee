#!/usr/bin/env bash
# Rebuilds one_lane.net.xml from the plain node/edge files (the .net.xml is committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
netconvert --node-files one_lane.nod.xml --edge-files one_lane.edg.xml --output-file one_lane.net.xml \
  --no-turnarounds true --offset.disable-normalization true
