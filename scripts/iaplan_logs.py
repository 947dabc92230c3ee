"""Readers for iaplan's output files, shared by the plotting and replay scripts.

Every reader checks what it needs and raises InputError with a message that names the file, the line or
the column, so that the scripts can print it and exit non-zero. Formats: docs/scenario.md (episode CSV,
manifest.json, road.json), include/iaplan/data/prediction_log.hpp (prediction log), include/iaplan/experiment/experiment.hpp
(experiment layout, metrics.csv).
"""

import json
import math
import os

import numpy as np
import pandas as pd


class InputError(Exception):
    """Missing or malformed input; the message names the culprit."""


EPISODE_COLUMNS = ["time_s", "vehicle_id", "role", "x_m", "y_m", "vx_mps", "vy_mps", "ax_mps2", "heading_rad",
                   "yaw_rate_radps", "lane_index", "length_m", "width_m"]
EPISODE_NUMERIC = [c for c in EPISODE_COLUMNS if c not in ("vehicle_id", "role")]

PREDICTION_COLUMNS = ["time_s", "hdv_id", "predictor", "origin_s_m", "step", "horizon_s", "pred_s_m", "pred_d_m",
                      "pred_x_m", "pred_y_m", "centre_s_m", "centre_d_m", "cov_ss_m2", "cov_sd_m2", "cov_dd_m2",
                      "radius", "semi_major_m", "semi_minor_m", "angle_rad"]
PREDICTION_REQUIRED = ["time_s", "hdv_id", "predictor", "origin_s_m", "step", "horizon_s", "pred_s_m", "pred_d_m",
                       "pred_x_m", "pred_y_m"]
REGION_COLUMNS = ["centre_s_m", "centre_d_m", "semi_major_m", "semi_minor_m", "angle_rad"]

LATERAL_MOTION_M = 0.1  # [m] sideways motion that starts a lane change

METRICS_REQUIRED = ["episode", "variant", "speed_class", "status", "min_distance_m"]


def read_json(path):
    if not os.path.isfile(path):
        raise InputError(f"{path}: file not found")
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise InputError(f"{path}:{e.lineno}: not valid JSON ({e.msg})") from None


def read_csv(path, required, numeric, what):
    """A CSV with the given required columns; `numeric` columns must parse as finite numbers."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: file not found ({what})")
    try:
        table = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot be read as a CSV file ({what}): {e}") from None
    missing = [c for c in required if c not in table.columns]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(repr(c) for c in missing)} ({what}; found "
                         f"{', '.join(table.columns)})")
    if table.empty:
        raise InputError(f"{path}: no data rows ({what})")
    for column in numeric:
        values = pd.to_numeric(table[column], errors="coerce")
        bad = ~np.isfinite(values.to_numpy(dtype=float))
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise InputError(f"{path}:{row + 2}: column '{column}': '{table[column].iloc[row]}' is not a finite "
                             f"number")
        table[column] = values
    return table


def read_episode(path):
    """An episode CSV (docs/scenario.md): one row per vehicle per step."""
    table = read_csv(path, EPISODE_COLUMNS, EPISODE_NUMERIC, "episode log")
    roles = set(table["role"])
    unknown = roles - {"AV", "HDV", "BG"}
    if unknown:
        raise InputError(f"{path}: column 'role': unknown value(s) {sorted(unknown)} (expected AV, HDV, BG)")
    return table


def vehicle_track(episode, vehicle_id, path):
    """The rows of one vehicle, sorted by time; an InputError naming the file if it is absent."""
    track = episode[episode["vehicle_id"] == vehicle_id].sort_values("time_s").reset_index(drop=True)
    if track.empty:
        raise InputError(f"{path}: column 'vehicle_id': no rows for '{vehicle_id}' (found "
                         f"{', '.join(sorted(set(episode['vehicle_id'])))})")
    return track


def read_predictions(path):
    """A prediction log: one row per horizon step and replanning instant. Region columns may be empty (a
    variant without uncertainty); they are NaN then."""
    table = read_csv(path, PREDICTION_COLUMNS, PREDICTION_REQUIRED[3:] + ["time_s"], "prediction log")
    for column in REGION_COLUMNS:
        text = table[column]
        values = pd.to_numeric(text, errors="coerce")
        bad = (text != "") & ~np.isfinite(values.to_numpy(dtype=float))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise InputError(f"{path}:{row + 2}: column '{column}': '{text.iloc[row]}' is not a number")
        table[column] = values
    table["step"] = table["step"].astype(int)
    return table


def read_metrics(path):
    table = read_csv(path, METRICS_REQUIRED, ["episode"], "experiment metrics")
    table["episode"] = table["episode"].astype(int)
    table["min_distance_m"] = pd.to_numeric(table["min_distance_m"], errors="coerce")
    ok = table["status"] == "ok"
    bad = ok & ~np.isfinite(table["min_distance_m"].to_numpy(dtype=float))
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(f"{path}:{row + 2}: column 'min_distance_m': empty or not a number on an 'ok' row")
    return table


def read_run_manifest(run_dir):
    path = os.path.join(run_dir, "manifest.json")
    manifest = read_json(path)
    if manifest.get("format") != "iaplan-run":
        raise InputError(f"{path}: key 'format' is {manifest.get('format')!r}, expected 'iaplan-run'")
    for key in ("scenario", "episodes"):
        if key not in manifest:
            raise InputError(f"{path}: key '{key}' missing")
    return manifest


def episode_entry(manifest, run_dir, index):
    """The manifest entry of episode `index` (its name, status, summary)."""
    for entry in manifest["episodes"]:
        if entry.get("index") == index:
            return entry
    indices = sorted(e.get("index") for e in manifest["episodes"])
    raise InputError(f"{os.path.join(run_dir, 'manifest.json')}: no episode with index {index} (has {indices})")


def with_road_frame(track, road):
    """A copy of a vehicle track with its road-frame position s_m, d_m (road: a Road)."""
    sd = [road.reference.to_frenet(x, y) for x, y in zip(track["x_m"], track["y_m"])]
    track = track.copy()
    track["s_m"] = [p[0] for p in sd]
    track["d_m"] = [p[1] for p in sd]
    return track


def box_corners(x, y, heading, length, width):
    c, k = math.cos(heading), math.sin(heading)
    return [(x + c * u - k * v, y + k * u + c * v)
            for u, v in ((0.5 * length, 0.5 * width), (-0.5 * length, 0.5 * width), (-0.5 * length, -0.5 * width),
                         (0.5 * length, -0.5 * width))]


def polygons_overlap(a, b):
    """Separating-axis test of two convex polygons (lists of corners)."""
    for poly in (a, b):
        for i in range(len(poly)):
            (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % len(poly)]
            nx, ny = y0 - y1, x1 - x0
            pa = [nx * x + ny * y for x, y in a]
            pb = [nx * x + ny * y for x, y in b]
            if max(pa) < min(pb) or max(pb) < min(pa):
                return False
    return True


def point_segment_distance(p, a, b):
    abx, aby = b[0] - a[0], b[1] - a[1]
    f = ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / max(abx * abx + aby * aby, 1e-12)
    f = min(max(f, 0.0), 1.0)
    return math.hypot(p[0] - a[0] - f * abx, p[1] - a[1] - f * aby)


def box_clearance(a, b):
    """Distance [m] between two boxes (0 when they overlap)."""
    if polygons_overlap(a, b):
        return 0.0
    return min(point_segment_distance(corner, q[i], q[(i + 1) % len(q)])
               for p, q in ((a, b), (b, a)) for i in range(len(q)) for corner in p)


def lateral_motion_start(av, hdv, threshold_m=LATERAL_MOTION_M):
    """First time [s] at which the AV or the target (tracks with d_m, see with_road_frame) has moved
    threshold_m sideways from where it started (None: neither does)."""
    starts = []
    for track in (av, hdv):
        d = track["d_m"].to_numpy()
        moved = np.flatnonzero(np.abs(d - d[0]) > threshold_m)
        if moved.size:
            starts.append(float(track["time_s"].iloc[moved[0]]))
    return min(starts) if starts else None


def closest_approach(av, hdv, path, from_s=None):
    """(time, clearance) of the smallest box clearance between two tracks of the episode log `path`
    (world-frame boxes), at or after from_s when given."""
    joined = av.merge(hdv, on="time_s", suffixes=("_av", "_hdv"))
    if from_s is not None:
        joined = joined[joined["time_s"] >= from_s - 1e-9]
    if joined.empty:
        raise InputError(f"{path}: the AV and the target share no time_s")
    # Centre distance bounds the clearance from above; minus both half-diagonals, from below.
    centre = np.hypot(joined["x_m_av"] - joined["x_m_hdv"], joined["y_m_av"] - joined["y_m_hdv"]).to_numpy()
    reach = 0.5 * (np.hypot(joined["length_m_av"], joined["width_m_av"])
                   + np.hypot(joined["length_m_hdv"], joined["width_m_hdv"])).to_numpy()
    candidates = np.flatnonzero(centre - reach <= centre.min())
    best = (math.inf, float(joined["time_s"].iloc[0]))
    for k in candidates:
        r = joined.iloc[k]
        a = box_corners(r.x_m_av, r.y_m_av, r.heading_rad_av, r.length_m_av, r.width_m_av)
        b = box_corners(r.x_m_hdv, r.y_m_hdv, r.heading_rad_hdv, r.length_m_hdv, r.width_m_hdv)
        clearance = box_clearance(a, b)
        if clearance < best[0] - 1e-9:
            best = (clearance, float(r.time_s))
    return best[1], best[0]


class ReferenceLine:
    """The road's reference line from road.json, evaluated as src/common/reference_line.cpp does: linear
    position per segment, heading interpolated between vertex headings, straight beyond the ends; d is to the
    left of the line."""

    def __init__(self, points, path):
        pts = []
        for p in points:
            if len(p) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in p):
                raise InputError(f"{path}: key 'reference_line': {p!r} is not a finite [x, y] pair")
            if not pts or math.hypot(p[0] - pts[-1][0], p[1] - pts[-1][1]) >= 1e-3:
                pts.append((float(p[0]), float(p[1])))
        if len(pts) < 2:
            raise InputError(f"{path}: key 'reference_line': need at least two distinct points")
        self.points = np.array(pts)
        seg = np.diff(self.points, axis=0)
        self.s = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
        self.seg_heading = np.arctan2(seg[:, 1], seg[:, 0])
        n = len(pts)
        self.vertex_heading = np.empty(n)
        self.vertex_heading[0] = self.seg_heading[0]
        self.vertex_heading[-1] = self.seg_heading[-1]
        for i in range(1, n - 1):
            turn = wrap(self.seg_heading[i] - self.seg_heading[i - 1])
            self.vertex_heading[i] = wrap(self.seg_heading[i - 1] + 0.5 * turn)

    def evaluate(self, s_m):
        """(x, y, heading) at arc length s_m."""
        if s_m <= 0.0 or s_m >= self.s[-1]:
            at_start = s_m <= 0.0
            p = self.points[0] if at_start else self.points[-1]
            h = self.seg_heading[0] if at_start else self.seg_heading[-1]
            ds = s_m if at_start else s_m - self.s[-1]
            return p[0] + ds * math.cos(h), p[1] + ds * math.sin(h), h
        i = min(max(int(np.searchsorted(self.s, s_m, side="right")) - 1, 0), len(self.s) - 2)
        f = (s_m - self.s[i]) / (self.s[i + 1] - self.s[i])
        p = self.points[i] + f * (self.points[i + 1] - self.points[i])
        h = wrap(self.vertex_heading[i] + f * wrap(self.vertex_heading[i + 1] - self.vertex_heading[i]))
        return p[0], p[1], h

    def to_world(self, s_m, d_m):
        x, y, h = self.evaluate(s_m)
        return x - d_m * math.sin(h), y + d_m * math.cos(h)

    def to_frenet(self, x_m, y_m):
        """(s, d) of a world point: nearest segment, refined along the interpolated heading."""
        best = (math.inf, 0.0, 0.0)
        last = len(self.points) - 2
        for i in range(len(self.points) - 1):
            ux, uy = math.cos(self.seg_heading[i]), math.sin(self.seg_heading[i])
            dx, dy = x_m - self.points[i][0], y_m - self.points[i][1]
            along = dx * ux + dy * uy
            if i > 0:
                along = max(along, 0.0)
            if i < last:
                along = min(along, self.s[i + 1] - self.s[i])
            dist = math.hypot(dx - along * ux, dy - along * uy)
            if dist < best[0]:
                best = (dist, self.s[i] + along, -dx * uy + dy * ux)
        s_m, d_m = best[1], best[2]
        for _ in range(3):
            x, y, h = self.evaluate(s_m)
            tx, ty = math.cos(h), math.sin(h)
            along = (x_m - x) * tx + (y_m - y) * ty
            d_m = -(x_m - x) * ty + (y_m - y) * tx
            if abs(along) < 1e-9:
                break
            s_m += along
        return s_m, d_m


def wrap(angle):
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class Road:
    """road.json: the reference line and the lanes (centre offset d, width, speed limit)."""

    def __init__(self, path):
        road = read_json(path)
        if road.get("format") != "iaplan-road":
            raise InputError(f"{path}: key 'format' is {road.get('format')!r}, expected 'iaplan-road'")
        for key in ("reference_line", "lanes"):
            if key not in road:
                raise InputError(f"{path}: key '{key}' missing")
        self.reference = ReferenceLine(road["reference_line"], path)
        self.lanes = []
        for lane in road["lanes"]:
            for key in ("index", "centre_d_m", "width_m"):
                if key not in lane:
                    raise InputError(f"{path}: key 'lanes[].{key}' missing in {lane}")
            self.lanes.append(lane)
        if not self.lanes:
            raise InputError(f"{path}: key 'lanes' is empty")

    def lane_edges_d(self):
        """Lateral offsets [m] of every lane boundary, sorted."""
        edges = set()
        for lane in self.lanes:
            edges.add(round(lane["centre_d_m"] - 0.5 * lane["width_m"], 6))
            edges.add(round(lane["centre_d_m"] + 0.5 * lane["width_m"], 6))
        return sorted(edges)
