#!/usr/bin/env bash
# Rebuilds curved.net.xml from the plain node/edge files (the .net.xml is committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
netconvert --node-files curved.nod.xml --edge-files curved.edg.xml --output-file curved.net.xml \
  --no-turnarounds true --offset.disable-normalization true
