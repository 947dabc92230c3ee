#!/usr/bin/env bash
# Regenerates narrow4to3.nod.xml/.edg.xml (gen_shape.py samples the curve) and rebuilds narrow4to3.net.xml
# from them and the connection file (the .net.xml is committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
python3 gen_shape.py
netconvert --node-files narrow4to3.nod.xml --edge-files narrow4to3.edg.xml --connection-files narrow4to3.con.xml \
  --output-file narrow4to3.net.xml --no-turnarounds true --offset.disable-normalization true
