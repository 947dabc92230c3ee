#!/usr/bin/python3
"""Replays a logged iaplan episode in SUMO: every vehicle is moved to its logged pose at every step.

Usage:
  /usr/bin/python3 scripts/replay_in_sumo.py RUN_DIR EPISODE [--gui] [--delay MS] [--check]
                                             [--screenshot FILE.png [--screenshot-time T]] [--scenario CFG]

RUN_DIR is a run directory (simulate/generate output, or runs/<speed_class>/<variant>/ of an experiment);
EPISODE its episode index or name (0 or ep000000). The network comes from the scenario named in RUN_DIR's
manifest.json, looked up in sumo_scenarios/ of this repository (--scenario overrides). Vehicles are added on
the scenario's route ("main", else the first) with SUMO's own driving switched off, and placed with TraCI's
vehicle.moveToXY (keepRoute 2) each step: the log's box centre becomes SUMO's front bumper
(centre + length/2 along the heading) and the heading (CCW from +x) becomes SUMO's angle (degrees clockwise
from north, 90 − heading). AV red, target HDV blue, background grey.

--gui runs sumo-gui (following the AV; --delay MS between steps), otherwise plain sumo. --check reads every
vehicle's position and angle back after each step and exits with status 1 if one differs from the log by more
than 0.1 m (or 0.5°). --screenshot writes a sumo-gui screenshot at --screenshot-time (default: the AV's
closest approach to the target once either has begun to change lanes); the screenshot is the view canvas,
the window size minus sumo-gui's tool bars. Input errors name the file and column and exit with status 2.
"""

import argparse
import contextlib
import glob
import io
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from iaplan_logs import (InputError, Road, closest_approach, episode_entry, lateral_motion_start,  # noqa: E402
                         read_episode, read_run_manifest, vehicle_track, with_road_frame)

os.environ.setdefault("SUMO_HOME", "/usr/share/sumo")
try:
    import traci  # noqa: E402  (Debian's sumo-tools install it for /usr/bin/python3)
except ImportError:
    sys.path.append(os.path.join(os.environ["SUMO_HOME"], "tools"))
    import traci  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
POSITION_TOLERANCE_M = 0.1
ANGLE_TOLERANCE_DEG = 0.5
COLOURS = {"AV": (220, 20, 20, 255), "HDV": (30, 90, 230, 255), "BG": (150, 150, 150, 255)}
TYPES = {"AV": "av", "HDV": "hdv", "BG": "bg"}  # vTypes of the shipped route files; DEFAULT_VEHTYPE otherwise
VIEW = "View #0"


def find_scenario(run_dir, manifest, override):
    if override:
        if not os.path.isfile(override):
            raise InputError(f"{override}: scenario file not found (--scenario)")
        return override
    name = os.path.basename(manifest["scenario"])
    matches = sorted(glob.glob(os.path.join(REPO, "sumo_scenarios", "**", name), recursive=True))
    if not matches:
        raise InputError(f"{os.path.join(run_dir, 'manifest.json')}: key 'scenario': '{name}' is not in "
                         f"{os.path.join(REPO, 'sumo_scenarios')} (give it with --scenario)")
    if len(matches) > 1:
        raise InputError(f"{os.path.join(run_dir, 'manifest.json')}: key 'scenario': '{name}' matches "
                         f"{', '.join(matches)} (choose one with --scenario)")
    return matches[0]


def episode_name(manifest, run_dir, episode):
    if episode.isdigit():
        return episode_entry(manifest, run_dir, int(episode))["name"]
    names = [e.get("name") for e in manifest["episodes"]]
    if episode not in names:
        raise InputError(f"{os.path.join(run_dir, 'manifest.json')}: no episode named '{episode}' (has "
                         f"{', '.join(n for n in names if n)})")
    return episode


def front_bumper(row):
    """SUMO's vehicle position (front bumper centre) and angle [deg, clockwise from north] of a log row."""
    half = 0.5 * row["length_m"]
    x = row["x_m"] + half * math.cos(row["heading_rad"])
    y = row["y_m"] + half * math.sin(row["heading_rad"])
    return x, y, 90.0 - math.degrees(row["heading_rad"])


def screenshot_default_time(run_dir, table, path):
    """The AV's closest approach to the target (box clearance) once either has begun to change lanes, or
    the middle of the episode when the log has no AV or no target."""
    ids = set(table["vehicle_id"])
    if "ego" not in ids or "target" not in ids:
        return float(sorted(set(table["time_s"]))[len(set(table["time_s"])) // 2])
    road = Road(os.path.join(run_dir, "road.json"))
    av = with_road_frame(vehicle_track(table, "ego", path), road)
    hdv = with_road_frame(vehicle_track(table, "target", path), road)
    return closest_approach(av, hdv, path, lateral_motion_start(av, hdv))[0]


def sumo_command(args, scenario, step_s):
    binary = "sumo-gui" if args.gui or args.screenshot else "sumo"
    cmd = [binary, "-c", scenario, "--step-length", f"{step_s:g}", "--begin", "0",
           "--collision.action", "none", "--no-step-log", "true", "--no-warnings", "true",
           "--duration-log.disable", "true", "--seed", "1"]
    if binary == "sumo-gui":
        cmd += ["--start", "--quit-on-end", "--delay", str(args.delay), "--window-size", args.window_size,
                "--gui-settings-file", gui_settings_file(args)]
    return cmd


def gui_settings_file(args):
    """A small view-settings file: real-world vehicle shapes, lane markings, a light background."""
    path = os.path.join(args.work_dir, "replay_gui_settings.xml")
    with open(path, "w", encoding="utf-8") as f:
        f.write('<viewsettings>\n'
                '  <scheme name="iaplan replay">\n'
                '    <background backgroundColor="white" showGrid="0"/>\n'
                '    <edges laneEdgeMode="0" laneShowBorders="1" showLinkDecals="0" showRails="0"/>\n'
                '    <vehicles vehicleMode="0" vehicleQuality="2" minVehicleSize="1" vehicleExaggeration="1" '
                'showBlinker="0" vehicleName_show="0" '
                'vehicleName_color="white"/>\n'
                '  </scheme>\n'
                '</viewsettings>\n')
    return path


def route_id():
    routes = traci.route.getIDList()
    if not routes:
        raise InputError("the scenario's route file defines no route")
    return "main" if "main" in routes else routes[0]


def add_vehicle(vid, row, route, types):
    role = row["role"]
    type_id = TYPES[role] if TYPES[role] in types else "DEFAULT_VEHTYPE"
    traci.vehicle.add(vid, route, typeID=type_id, depart="now", departSpeed="0")
    traci.vehicle.setLength(vid, float(row["length_m"]))
    traci.vehicle.setWidth(vid, float(row["width_m"]))
    traci.vehicle.setColor(vid, COLOURS[role])
    traci.vehicle.setSpeedMode(vid, 0)
    traci.vehicle.setLaneChangeMode(vid, 0)


def replay(args, table, scenario, step_s, path):
    times = sorted(set(table["time_s"]))
    by_time = {t: rows for t, rows in table.groupby("time_s")}
    screenshot_t = None
    if args.screenshot:
        screenshot_t = args.screenshot_time if args.screenshot_time is not None else \
            screenshot_default_time(args.run_dir, table, path)
        screenshot_t = min(times, key=lambda t: abs(t - screenshot_t))
    with contextlib.redirect_stdout(io.StringIO()):  # traci prints "Retrying in 1 seconds" while SUMO starts
        traci.start(sumo_command(args, scenario, step_s))
    worst = (0.0, 0.0, None, None)
    checked = 0
    try:
        route = route_id()
        types = set(traci.vehicletype.getIDList())
        present = set()
        if args.gui or args.screenshot:
            traci.gui.setSchema(VIEW, "iaplan replay")
        for t in times:
            rows = by_time[t]
            ids = set(rows["vehicle_id"])
            for vid in sorted(present - ids):
                traci.vehicle.remove(vid)
            present &= ids
            expected = {}
            for row in rows.to_dict("records"):
                vid = row["vehicle_id"]
                if vid not in present:
                    add_vehicle(vid, row, route, types)
                    present.add(vid)
                x, y, angle = front_bumper(row)
                traci.vehicle.moveToXY(vid, "", -1, x, y, angle=angle, keepRoute=2, matchThreshold=100)
                traci.vehicle.setSpeed(vid, max(0.0, math.hypot(row["vx_mps"], row["vy_mps"])))
                expected[vid] = (x, y, angle)
            if (args.gui or args.screenshot) and "ego" in ids:
                # Follow the AV by centring the view on its logged centre (deterministic, unlike
                # gui.trackVehicle, whose camera lags when the simulation runs faster than the drawing).
                ego = rows[rows["vehicle_id"] == "ego"].iloc[0]
                traci.gui.setOffset(VIEW, float(ego["x_m"]), float(ego["y_m"]))
                traci.gui.setZoom(VIEW, args.zoom)
            if screenshot_t is not None and abs(t - screenshot_t) < 1e-9:
                # SUMO writes the screenshot at the end of the next simulation step, i.e. of this pose.
                traci.gui.screenshot(VIEW, os.path.abspath(args.screenshot))
            traci.simulationStep(t)  # runs SUMO up to the logged time (one step for an evenly spaced log)
            if args.check:
                if abs(traci.simulation.getTime() - t) > 1e-6:
                    raise MismatchError(f"SUMO is at t = {traci.simulation.getTime():.3f} s, the log at {t:.3f} s "
                                        f"(step length {step_s:g} s)")
                for vid, (x, y, angle) in expected.items():
                    gx, gy = traci.vehicle.getPosition(vid)
                    error_m = math.hypot(gx - x, gy - y)
                    error_deg = abs((traci.vehicle.getAngle(vid) - angle + 180.0) % 360.0 - 180.0)
                    checked += 1
                    if error_m > worst[0] or error_deg > worst[1]:
                        worst = (max(worst[0], error_m), max(worst[1], error_deg), vid, t)
                    if error_m > POSITION_TOLERANCE_M or error_deg > ANGLE_TOLERANCE_DEG:
                        raise MismatchError(f"{vid} at t = {t:.2f} s: SUMO has ({gx:.3f}, {gy:.3f}) at "
                                            f"{traci.vehicle.getAngle(vid):.2f}°, the log ({x:.3f}, {y:.3f}) at "
                                            f"{angle:.2f}° (front bumper): {error_m:.3f} m, {error_deg:.2f}°")
    finally:
        traci.close()
    return checked, worst


class MismatchError(Exception):
    """SUMO's pose differs from the logged one."""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir")
    parser.add_argument("episode", help="episode index (0) or name (ep000000)")
    parser.add_argument("--gui", action="store_true", help="run sumo-gui (default: plain sumo)")
    parser.add_argument("--delay", type=int, default=100, help="sumo-gui delay between steps [ms] (default 100)")
    parser.add_argument("--check", action="store_true",
                        help=f"compare SUMO's poses with the log after every step; exit 1 above "
                        f"{POSITION_TOLERANCE_M:g} m or {ANGLE_TOLERANCE_DEG:g}°")
    parser.add_argument("--screenshot", help="write a sumo-gui screenshot (PNG) of one step (implies sumo-gui)")
    parser.add_argument("--screenshot-time", type=float,
                        help="time [s] of the screenshot (default: the AV's closest approach to the target once "
                        "either has begun to change lanes)")
    parser.add_argument("--window-size", default="1280,480", help="sumo-gui window size W,H (default 1280,480)")
    parser.add_argument("--zoom", type=float, default=2500.0, help="sumo-gui zoom in %% (default 2500)")
    parser.add_argument("--scenario", help="SUMO .sumocfg to use instead of the manifest's scenario")
    args = parser.parse_args(argv)
    try:
        manifest = read_run_manifest(args.run_dir)
        name = episode_name(manifest, args.run_dir, args.episode)
        path = os.path.join(args.run_dir, "episodes", name + ".csv")
        table = read_episode(path)
        scenario = find_scenario(args.run_dir, manifest, args.scenario)
        times = sorted(set(table["time_s"]))
        step_s = round(times[1] - times[0], 6) if len(times) > 1 else 0.1
        if args.window_size.count(",") != 1 or not all(p.isdigit() for p in args.window_size.split(",")):
            raise InputError(f"--window-size: '{args.window_size}' is not W,H")
        with tempfile.TemporaryDirectory(prefix="iaplan_replay_") as work_dir:
            args.work_dir = work_dir  # the sumo-gui view settings
            checked, worst = replay(args, table, scenario, step_s, path)
    except InputError as e:
        print(f"replay_in_sumo: error: {e}", file=sys.stderr)
        return 2
    except MismatchError as e:
        print(f"replay_in_sumo: check failed: {e}", file=sys.stderr)
        return 1
    except traci.exceptions.TraCIException as e:
        print(f"replay_in_sumo: error: SUMO refused a command ({path}): {e}", file=sys.stderr)
        return 2
    summary = f"replayed {path} ({len(times)} steps of {step_s:g} s) on {scenario}"
    if args.check:
        summary += (f"; check passed: {checked} poses, largest difference {worst[0]:.2e} m and {worst[1]:.2e}°"
                    + (f" ({worst[2]} at {worst[3]:.2f} s)" if worst[2] else ""))
    if args.screenshot:
        summary += f"; screenshot {args.screenshot}"
    print(f"replay_in_sumo: {summary}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
