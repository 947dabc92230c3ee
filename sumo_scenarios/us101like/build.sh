#!/usr/bin/env bash
# Rebuilds the network from the plain node/edge files (the .net.xml file is committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
netconvert --node-files us101like.nod.xml --edge-files us101like.edg.xml --output-file us101like.net.xml \
  --no-turnarounds true --offset.disable-normalization true
