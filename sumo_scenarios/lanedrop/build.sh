#!/usr/bin/env bash
# Rebuilds lanedrop.net.xml from the plain node/edge/connection files (the .net.xml is committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
netconvert --node-files lanedrop.nod.xml --edge-files lanedrop.edg.xml --connection-files lanedrop.con.xml \
  --output-file lanedrop.net.xml --no-turnarounds true --offset.disable-normalization true
