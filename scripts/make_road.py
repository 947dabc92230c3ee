#!/usr/bin/env python3
"""The road generator: builds SUMO merge and lane-change roads from a small JSON spec, over netconvert.

    /usr/bin/python3 scripts/make_road.py SPEC.road.json [SPEC...] [--out-dir DIR] [--check]
    /usr/bin/python3 scripts/make_road.py --set sumo_scenarios/roads/roads.json [--only NAME] [--check]

A spec is one of two forms (docs/roads.md):

* a **family road**, `"kind": "lane_drop" | "on_ramp" | "lane_change"`, from the parameters of the road family:
  `through_lanes`, `lane_width_m` (3.0-3.9), `speed_kmh` (60-130), `lane_end_m` (where the ending lane ends),
  `accel_lane_m` (on_ramp: the acceleration lane's length), `turn_deg` (the road's change of heading at the lane
  end's node, positive = left), `curve` (`start_m`, `radius_m` at least the motorway minimum for the speed,
  `angle_deg`, positive = left), `node_spacing_m` / `node_turn_deg` (a node every so many metres, each turning
  the road by that many degrees, alternating, as OpenStreetMap draws a road) and `length_m`;
* an **edge list**, `"edges": [{"id", "lanes", "segments": [["straight", L] | ["arc", R, deg]]}]` with the line
  the segments follow (`"anchor": "left" | "right" | "centre"`, the road edge or centre that runs on continuously),
  `connections` and `routes`: any road that the family does not cover.

It writes NAME.nod.xml, NAME.edg.xml, NAME.con.xml, NAME.rou.xml, NAME.sumocfg and (by netconvert) NAME.net.xml into
the spec's folder (or --out-dir), and with --check loads the network in SUMO for one step and fails on any error or
warning. Bad input exits 2 with the file, the key and what was expected; nothing is left half-written under its final
name (every file is written to a temporary name and renamed).
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

STEP_M = 20.0  # arcs are sampled every ~20 m at most
SAGITTA_M = 0.02  # ... and finer where a 20 m chord would lie further than this inside the arc


def arc_step_m(radius_m):
    """The chord length of an arc's samples: SUMO's vehicles drive the chords and the planner the smooth curve
    through their ends, which part by the sagitta c^2 / (8 R)."""
    return min(STEP_M, math.sqrt(8.0 * radius_m * SAGITTA_M))
# The smallest curve radius for a design speed on a motorway (AASHTO, e_max = 8 %), km/h -> m; between the rows
# the next higher speed's radius applies.
MIN_RADIUS_M = [(60, 123.0), (70, 175.0), (80, 229.0), (90, 303.0), (100, 394.0), (110, 492.0), (120, 667.0),
                (130, 875.0)]


class SpecError(Exception):
    """A bad spec: the message names the file, the key and what was expected."""


def min_radius_m(speed_kmh):
    for kmh, radius in MIN_RADIUS_M:
        if speed_kmh <= kmh + 1e-9:
            return radius
    return MIN_RADIUS_M[-1][1]


# ---------------------------------------------------------------------------------------------------- geometry


def follow(start, segments, step_m=None):
    """Points (x, y, heading) along the segments from start = (x, y, heading), every ~step_m on arcs (by default
    arc_step_m of the arc's radius)."""
    x, y, h = start
    pts = [(x, y, h)]
    for seg in segments:
        if seg[0] == "straight":
            x, y = x + seg[1] * math.cos(h), y + seg[1] * math.sin(h)
            pts.append((x, y, h))
        elif seg[0] == "turn":  # a kink: the heading changes at this point
            h += math.radians(seg[1])
            pts[-1] = (x, y, h)
        else:
            radius, angle = seg[1], math.radians(seg[2])
            n = max(1, round(radius * abs(angle) / (step_m or arc_step_m(radius))))
            side = 1.0 if angle > 0 else -1.0
            cx, cy = x - side * radius * math.sin(h), y + side * radius * math.cos(h)  # centre of the circle
            for i in range(1, n + 1):
                hi = h + angle * i / n
                pts.append((cx + side * radius * math.sin(hi), cy - side * radius * math.cos(hi), hi))
            x, y, h = pts[-1]
    return pts


def shifted_left(pts, offset_m):
    return [(x - offset_m * math.sin(h), y + offset_m * math.cos(h), h) for x, y, h in pts]


def fmt(points):
    return " ".join(f"{x:.2f},{y:.2f}" for x, y, *_ in points)


# ---------------------------------------------------------------------------------------------- spec checking


class Reader:
    """Reads keys of one spec, collecting every error (file, key, value, what was expected) before failing."""

    def __init__(self, spec, source):
        self.spec, self.source, self.errors = spec, source, []

    def error(self, key, message):
        self.errors.append(f"{self.source}: key '{key}': {message}")

    def number(self, key, default=None, lo=None, hi=None):
        value = self.spec.get(key, default)
        if value is None:
            self.error(key, "missing (expected a number)")
            return 0.0
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.error(key, f"value {json.dumps(value)} is not a number")
            return 0.0
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            self.error(key, f"value {value} is out of range (expected {lo} to {hi})")
        return float(value)

    def integer(self, key, default=None, lo=None, hi=None):
        value = self.number(key, default, lo, hi)
        if value != int(value):
            self.error(key, f"value {value} is not a whole number")
        return int(value)

    def finish(self, known):
        for key in self.spec:
            if key not in known:
                self.error(key, "unknown key (expected one of " + ", ".join(sorted(known)) + ")")
        if self.errors:
            raise SpecError("\n".join(self.errors))


FAMILY_KEYS = {"name", "kind", "through_lanes", "lane_width_m", "speed_kmh", "lane_end_m", "accel_lane_m",
               "turn_deg", "curve", "node_spacing_m", "node_turn_deg", "length_m", "description"}
EDGE_LIST_KEYS = {"name", "description", "lane_width_m", "speed_mps", "anchor", "arc_step_m", "edges",
                  "connections", "routes", "nodes"}


def read_family(spec, source):
    """The checked parameters of a family road (SpecError naming every bad key)."""
    r = Reader(spec, source)
    kind = spec.get("kind")
    if kind not in ("lane_drop", "on_ramp", "lane_change"):
        r.error("kind", f"value {json.dumps(kind)} (expected lane_drop, on_ramp or lane_change)")
    lanes = r.integer("through_lanes", 2, 1 if kind == "on_ramp" else 2, 5)
    width = r.number("lane_width_m", 3.5, 3.0, 3.9)
    speed_kmh = r.number("speed_kmh", None, 60.0, 130.0)
    length = r.number("length_m", 2000.0, 500.0, 10000.0)
    end = r.number("lane_end_m", 600.0, 300.0, length - 200.0) if kind != "lane_change" else None
    accel = r.number("accel_lane_m", 250.0, 100.0, 600.0) if kind == "on_ramp" else 0.0
    turn = r.number("turn_deg", 0.0, -15.0, 15.0)
    spacing = r.number("node_spacing_m", 0.0, 0.0, length)
    node_turn = r.number("node_turn_deg", 0.0, -5.0, 5.0)
    if 0.0 < spacing < 50.0:
        r.error("node_spacing_m", f"value {spacing} (expected 0 for none, or at least 50 m)")
    curve = spec.get("curve")
    arc = None
    if curve is not None:
        if not isinstance(curve, dict):
            r.error("curve", f"value {json.dumps(curve)} (expected an object with start_m, radius_m, angle_deg)")
        else:
            c = Reader(curve, source + ": curve")
            start = c.number("start_m", None, 0.0, length)
            radius = c.number("radius_m", None, 1.0, 100000.0)
            angle = c.number("angle_deg", None, -90.0, 90.0)
            c.finish({"start_m", "radius_m", "angle_deg"})
            if 60.0 <= speed_kmh <= 130.0 and radius < min_radius_m(speed_kmh) - 1e-9:
                r.error("curve.radius_m", f"value {radius} is below the motorway minimum for {speed_kmh:g} km/h "
                        f"({min_radius_m(speed_kmh):g} m)")
            if start + radius * math.radians(abs(angle)) > length:
                r.error("curve", "the curve ends beyond length_m")
            arc = (start, radius, angle)
    r.finish(FAMILY_KEYS)
    return dict(kind=kind, lanes=lanes, width=width, speed_kmh=speed_kmh, length=length, end=end, accel=accel,
                turn=turn, spacing=spacing, node_turn=node_turn, arc=arc)


def family_to_edges(spec, source):
    """A family road as an edge list (the same dict form as a hand-written edge-list spec)."""
    p = read_family(spec, source)
    kind, lanes, width, length, end, accel = p["kind"], p["lanes"], p["width"], p["length"], p["end"], p["accel"]
    turn, spacing, node_turn, arc = p["turn"], p["spacing"], p["node_turn"], p["arc"]
    edges = family_edges(kind, lanes, length, end, accel, turn, spacing, node_turn, arc)
    connections = []
    for a, b in zip(edges, edges[1:]):
        drop = a["lanes"] - b["lanes"]  # lanes ending on the right (the anchor is the left edge)
        for lane in range(a["lanes"]):
            connections.append([a["id"], b["id"], lane, max(0, lane - max(drop, 0))])
    route = [e["id"] for e in edges]
    out = {"name": spec.get("name", ""), "lane_width_m": width, "speed_mps": round(p["speed_kmh"] / 3.6, 2),
           "anchor": "left", "edges": edges, "connections": connections, "routes": {"main": route}}
    if kind == "on_ramp":
        add_ramp(out, edges, width)
    return out


def family_edges(kind, lanes, length, end, accel, turn, spacing, node_turn, arc):
    """The edges of a family road along its left edge: cut at the lane end (and an on-ramp's join) and at the
    OSM-style nodes, each with its lanes and the straight, arc and turn segments between its nodes."""
    # Node positions (arc length along the anchor line): the lane end, the ramp's join, the OSM-style nodes.
    cuts = {}
    if kind == "lane_drop":
        cuts[end] = "end"
    elif kind == "on_ramp":
        cuts[end - accel] = "join"
        cuts[end] = "end"
    if spacing > 0.0:
        k = 1
        while k * spacing < length - 1.0:
            s = k * spacing
            if all(abs(s - c) > 20.0 for c in cuts):
                cuts[s] = "node"
            k += 1
    points = sorted(cuts)
    # The anchor line's segments up to each node: straight and arc pieces, then the turn at that node.
    turns = {}
    sign = 1.0
    for s in points:
        if cuts[s] == "end" and turn != 0.0:
            turns[s] = turn
        elif cuts[s] == "node" and node_turn != 0.0:
            turns[s] = sign * node_turn
            sign = -sign

    def pieces(s0, s1):
        """Segments of the anchor line from arc length s0 to s1 (the curve where it overlaps)."""
        out = []
        if arc is None or s1 <= arc[0] or s0 >= arc[0] + arc[1] * math.radians(abs(arc[2])):
            return [("straight", s1 - s0)]
        a0, radius, angle = arc
        a1 = a0 + radius * math.radians(abs(angle))
        lo, hi = max(s0, a0), min(s1, a1)
        if lo > s0:
            out.append(("straight", lo - s0))
        out.append(("arc", radius, angle * (hi - lo) / (a1 - a0)))
        if s1 > hi:
            out.append(("straight", s1 - hi))
        return out

    bounds = [0.0] + points + [length]
    edges = []
    for i in range(len(bounds) - 1):
        s0, s1 = bounds[i], bounds[i + 1]
        segs = []
        if s0 in turns:
            segs.append(("turn", turns[s0]))
        segs += pieces(s0, s1)
        n = lanes
        if kind == "lane_drop" and s1 <= end + 1e-9:
            n = lanes + 1
        if kind == "on_ramp" and s0 >= end - accel - 1e-9 and s1 <= end + 1e-9:
            n = lanes + 1
        edges.append({"id": f"e{i}", "lanes": n, "segments": segs})
    # Names: the edge whose lane ends is "approach" (lane_drop) or "accel" (on_ramp); the first one "upstream".
    names = {}
    for i, s in enumerate(bounds[:-1]):
        if kind == "lane_drop" and abs(bounds[i + 1] - end) < 1e-9:
            names[i] = "approach"
        if kind == "on_ramp" and abs(s - (end - accel)) < 1e-9:
            names[i] = "accel"
    for i, e in enumerate(edges):
        e["id"] = names.get(i, f"e{i}")
    return edges


def add_ramp(out, edges, width):
    """The on-ramp: a one-lane edge that joins the acceleration lane from the right, tangentially. The route "main"
    is the ramp's (the AV's), "mainline" the through lanes'. The mainline before the join keeps its lanes."""
    accel = next(i for i, e in enumerate(edges) if e["id"] == "accel")
    upstream = edges[:accel]
    out["connections"] = [c for c in out["connections"] if c[1] != "accel"]
    last = upstream[-1]
    for lane in range(last["lanes"]):
        out["connections"].append([last["id"], "accel", lane, lane + 1])
    out["connections"].append(["ramp", "accel", 0, 0])
    out["ramp"] = {"id": "ramp", "lanes": 1, "length_m": 250.0, "join": "accel"}
    out["routes"] = {"main": ["ramp"] + [e["id"] for e in edges[accel:]],
                     "mainline": [e["id"] for e in edges]}


def check_edge_list(spec, source):
    r = Reader(spec, source)
    r.number("lane_width_m", None, 2.5, 5.0)
    r.number("speed_mps", None, 1.0, 60.0)
    if spec.get("anchor", "left") not in ("left", "right", "centre"):
        r.error("anchor", f"value {json.dumps(spec.get('anchor'))} (expected left, right or centre)")
    edges = spec.get("edges")
    if not isinstance(edges, list) or not edges:
        r.error("edges", "expected a non-empty list of {id, lanes, segments}")
        edges = []
    ids = {"ramp"} if "ramp" in spec else set()
    for k, e in enumerate(edges):
        where = f"edges[{k}]"
        if not isinstance(e, dict) or not isinstance(e.get("id"), str) or not isinstance(e.get("lanes"), int):
            r.error(where, "expected {\"id\": string, \"lanes\": integer, \"segments\": list}")
            continue
        ids.add(e["id"])
        for j, seg in enumerate(e.get("segments", [])):
            ok = isinstance(seg, (list, tuple)) and seg and (
                (seg[0] in ("straight", "turn") and len(seg) == 2) or (seg[0] == "arc" and len(seg) == 3))
            if not ok or not all(isinstance(v, (int, float)) for v in seg[1:]):
                r.error(f"{where}.segments[{j}]",
                        f"value {json.dumps(seg)} (expected [\"straight\", m], [\"turn\", deg] or [\"arc\", m, deg])")
    nodes = spec.get("nodes")
    if nodes is not None and (not isinstance(nodes, list) or len(nodes) != len(edges) + 1 or
                              not all(isinstance(n, str) for n in nodes)):
        r.error("nodes", f"value {json.dumps(nodes)} (expected {len(edges) + 1} node ids, one more than edges)")
    for j, c in enumerate(spec.get("connections", [])):
        if not (isinstance(c, list) and len(c) == 4 and c[0] in ids and c[1] in ids):
            r.error(f"connections[{j}]", f"value {json.dumps(c)} (expected [from edge, to edge, from lane, to lane])")
    for name, route in spec.get("routes", {}).items():
        if not isinstance(route, list) or not all(e in ids for e in route):
            r.error(f"routes.{name}", f"value {json.dumps(route)} (expected a list of edge ids)")
    r.finish(EDGE_LIST_KEYS | {"ramp"})


# -------------------------------------------------------------------------------------------------- writing


def atomic_write(path, text):
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp_" + os.path.basename(path))
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def header(what, spec):
    note = spec.get("description", "")
    text = f'<?xml version="1.0" encoding="UTF-8"?>\n<!-- Generated by scripts/make_road.py from {spec["name"]}.road.json'
    if note and what == "nodes":
        text += ":\n     " + note.replace("--", "-")
    return text + ". -->\n"


def shapes_of(spec):
    """(edge id, lanes, shape points of the edge's left road edge) along the anchor line."""
    width = spec["lane_width_m"]
    anchor = spec.get("anchor", "left")
    start = (0.0, 0.0, 0.0)
    out = []
    for e in spec["edges"]:
        line = follow(start, e["segments"], spec.get("arc_step_m"))
        offset = {"left": 0.0, "right": e["lanes"] * width, "centre": 0.5 * e["lanes"] * width}[anchor]
        out.append((e["id"], e["lanes"], shifted_left(line, offset)))
        start = line[-1]
    return out


def ramp_shape(shapes, ramp, width):
    """The ramp's left edge: it ends where the acceleration edge's right edge starts, arriving from the right at
    a 4-degree angle over its length, so that its lane continues into the acceleration lane."""
    accel = next(s for s in shapes if s[0] == ramp["join"])
    x, y, h = accel[2][0]
    lanes = accel[1]
    # The acceleration lane's left edge (lane 0 is rightmost) where it starts.
    ex, ey = x + (lanes - 1) * width * math.sin(h), y - (lanes - 1) * width * math.cos(h)
    angle = math.radians(4.0)
    hr = h + angle
    length = ramp["length_m"]
    sx, sy = ex - length * math.cos(hr), ey - length * math.sin(hr)
    return [(sx, sy, hr), (ex, ey, hr)]


def render(spec):
    """The plain XML files of a checked edge-list spec, as {suffix: text}."""
    name = spec["name"]
    shapes = shapes_of(spec)
    width, speed = spec["lane_width_m"], spec["speed_mps"]
    ids = spec.get("nodes") or [f"n{i}" for i in range(len(shapes) + 1)]
    # A node between two edges lies at the end of the first one's shape, or at the start of the second's where that
    # one has fewer lanes (the shapes part there where the anchor is not the left edge).
    nodes = [(ids[0], shapes[0][2][0])]
    for i, (_, lanes, shape) in enumerate(shapes):
        after = shapes[i + 1] if i + 1 < len(shapes) else None
        nodes.append((ids[i + 1], after[2][0] if after and after[1] < lanes else shape[-1]))
    edges = [(eid, lanes, shape, ids[i], ids[i + 1]) for i, (eid, lanes, shape) in enumerate(shapes)]
    if "ramp" in spec:
        ramp = ramp_shape(shapes, spec["ramp"], width)
        join = next(i for i, s in enumerate(shapes) if s[0] == spec["ramp"]["join"])
        nodes.append(("r0", ramp[0]))
        edges.append(("ramp", 1, ramp, "r0", f"n{join}"))
    nod = header("nodes", spec) + "<nodes>\n"
    for node_id, (x, y, *_) in nodes:
        nod += f'    <node id="{node_id}" x="{x:.2f}" y="{y:.2f}"/>\n'
    nod += "</nodes>\n"
    edg = header("edges", spec) + "<edges>\n"
    for eid, lanes, shape, fr, to in edges:
        edg += (f'    <edge id="{eid}" from="{fr}" to="{to}" numLanes="{lanes}" speed="{speed:.2f}" '
                f'width="{width:.2f}" priority="1"\n          shape="{fmt(shape)}"/>\n')
    edg += "</edges>\n"
    con = header("connections", spec) + "<connections>\n"
    for fr, to, fl, tl in spec.get("connections", []):
        con += f'    <connection from="{fr}" to="{to}" fromLane="{fl}" toLane="{tl}"/>\n'
    con += "</connections>\n"
    rou = header("routes", spec) + "<!-- iaplan inserts its own vehicles; only the routes are needed. -->\n<routes>\n"
    for rid, route in spec.get("routes", {"main": [e[0] for e in shapes]}).items():
        rou += f'    <route id="{rid}" edges="{" ".join(route)}"/>\n'
    rou += "</routes>\n"
    cfg = (header("configuration", spec) + "<configuration>\n    <input>\n"
           f'        <net-file value="{name}.net.xml"/>\n        <route-files value="{name}.rou.xml"/>\n'
           "    </input>\n    <time>\n        <step-length value=\"0.1\"/>\n    </time>\n</configuration>\n")
    return {".nod.xml": nod, ".edg.xml": edg, ".con.xml": con, ".rou.xml": rou, ".sumocfg": cfg}


def netconvert(folder, name, has_connections):
    """NAME.net.xml from the plain files, built in a scratch folder and moved into place. netconvert's header
    names the time it ran: the date is dropped so that the same spec gives the same bytes."""
    with tempfile.TemporaryDirectory(dir=folder, prefix=".netconvert_") as scratch:
        args = ["netconvert", "--node-files", os.path.abspath(os.path.join(folder, f"{name}.nod.xml")),
                "--edge-files", os.path.abspath(os.path.join(folder, f"{name}.edg.xml"))]
        if has_connections:
            args += ["--connection-files", os.path.abspath(os.path.join(folder, f"{name}.con.xml"))]
        args += ["--output-file", f"{name}.net.xml", "--no-turnarounds", "true",
                 "--offset.disable-normalization", "true"]
        run = subprocess.run(args, cwd=scratch, capture_output=True, text=True)
        if run.returncode != 0:
            raise SpecError(f"netconvert failed on {folder}/{name}: {run.stderr.strip()}")
        with open(os.path.join(scratch, f"{name}.net.xml")) as f:
            text = f.read()
    text = re.sub(r"<!-- generated on [0-9-]+ [0-9:]+ by", "<!-- generated by", text, count=1)
    text = text.replace(os.path.abspath(folder) + os.sep, "")
    atomic_write(os.path.join(folder, f"{name}.net.xml"), text)
    return [line for line in run.stderr.splitlines() if line.startswith("Warning")]


def sumo_check(folder, name):
    """SUMO's own check: load the network and the routes and run one step; any error or warning fails."""
    run = subprocess.run(["sumo", "-c", f"{name}.sumocfg", "--end", "1", "--no-step-log", "true",
                          "--duration-log.disable", "true"], cwd=folder, capture_output=True, text=True)
    problems = [line for line in (run.stdout + run.stderr).splitlines() if line.startswith(("Warning", "Error"))]
    if run.returncode != 0 or problems:
        raise SpecError(f"SUMO rejects {folder}/{name}.sumocfg: " + "; ".join(problems or [run.stderr.strip()]))


def build(spec_path, out_dir=None, check=False):
    source = spec_path
    try:
        with open(spec_path) as f:
            spec = json.load(f)
    except OSError as e:
        raise SpecError(f"{source}: cannot read ({e.strerror})")
    except json.JSONDecodeError as e:
        raise SpecError(f"{source}: not JSON (line {e.lineno}: {e.msg})")
    if not isinstance(spec, dict):
        raise SpecError(f"{source}: expected a JSON object")
    name = os.path.basename(spec_path).removesuffix(".road.json")
    if spec.get("name", name) != name:
        raise SpecError(f"{source}: key 'name': value {json.dumps(spec['name'])} (expected '{name}', the file's name)")
    spec["name"] = name
    edge_list = family_to_edges(spec, source) if "kind" in spec else spec
    if "description" in spec:
        edge_list["description"] = spec["description"]
    check_edge_list(edge_list, source)
    folder = out_dir or os.path.dirname(os.path.abspath(spec_path))
    os.makedirs(folder, exist_ok=True)
    for suffix, text in render(edge_list).items():
        if suffix == ".con.xml" and not edge_list.get("connections"):
            continue
        atomic_write(os.path.join(folder, name + suffix), text)
    warnings = netconvert(folder, name, bool(edge_list.get("connections")))
    if check:
        if warnings:
            raise SpecError(f"netconvert warns on {folder}/{name}: " + "; ".join(warnings))
        sumo_check(folder, name)
    return os.path.join(folder, name + ".sumocfg")


def road_set(path, only):
    """The spec files of a road set: {"roads": {name: "DIR/NAME.sumocfg"}} (the file `iaplan experiment --roads`
    reads), each road's spec beside its .sumocfg as NAME.road.json."""
    try:
        with open(path) as f:
            roads = json.load(f)["roads"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise SpecError(f"{path}: expected a JSON object {{\"roads\": {{name: path.sumocfg}}}} ({e})")
    folder = os.path.dirname(os.path.abspath(path))
    out = []
    for name, cfg in roads.items():
        if only not in (None, name):
            continue
        if not isinstance(cfg, str) or not cfg.endswith(".sumocfg"):
            raise SpecError(f"{path}: key 'roads.{name}': value {json.dumps(cfg)} (expected a path to a .sumocfg)")
        out.append(os.path.join(folder, cfg.removesuffix(".sumocfg") + ".road.json"))
    if only is not None and not out:
        raise SpecError(f"{path}: --only {only}: no such road (expected one of {', '.join(roads)})")
    return out


def main(argv=None):
    os.environ.setdefault("SUMO_HOME", "/usr/share/sumo")
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("specs", nargs="*", help="NAME.road.json files")
    p.add_argument("--set", help="a road set (roads.json): build every road it lists")
    p.add_argument("--only", help="with --set: build only this road")
    p.add_argument("--out-dir", help="write the files here instead of beside each spec")
    p.add_argument("--check", action="store_true", help="fail on netconvert warnings; load each road in SUMO")
    args = p.parse_args(argv)
    specs = list(args.specs)
    try:
        if args.set:
            specs += road_set(args.set, args.only)
        if not specs:
            raise SpecError("no spec given (expected NAME.road.json files or --set roads.json)")
        for spec in specs:
            print(build(spec, args.out_dir, args.check))
    except SpecError as e:
        print(f"make_road.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
