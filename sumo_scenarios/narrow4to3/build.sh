#!/usr/bin/env bash
# Rebuilds narrow4to3 from its spec, narrow4to3.road.json, with the road generator (docs/roads.md): the plain files and the
# committed narrow4to3.net.xml.
set -euo pipefail
cd "$(dirname "$0")"
/usr/bin/python3 ../../scripts/make_road.py narrow4to3.road.json --check
