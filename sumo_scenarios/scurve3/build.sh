#!/usr/bin/env bash
# Regenerates scurve3.nod.xml/.edg.xml (gen_shape.py samples the curves) and rebuilds scurve3.net.xml (committed).
set -euo pipefail
cd "$(dirname "$0")"
export SUMO_HOME="${SUMO_HOME:-/usr/share/sumo}"
python3 gen_shape.py
netconvert --node-files scurve3.nod.xml --edge-files scurve3.edg.xml --output-file scurve3.net.xml \
  --no-turnarounds true --offset.disable-normalization true
