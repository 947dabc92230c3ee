#!/usr/bin/env bash
# Rebuilds widen2to3 from its spec, widen2to3.road.json, with the road generator (docs/roads.md): the plain files and the
# committed widen2to3.net.xml.
set -euo pipefail
cd "$(dirname "$0")"
/usr/bin/python3 ../../scripts/make_road.py widen2to3.road.json --check
