#!/usr/bin/env bash
# Rebuilds scurve3 from its spec, scurve3.road.json, with the road generator (docs/roads.md): the plain files and the
# committed scurve3.net.xml.
set -euo pipefail
cd "$(dirname "$0")"
/usr/bin/python3 ../../scripts/make_road.py scurve3.road.json --check
