"""``quadsitl mission upload|download|clear|start|validate|convert``: mission files and vehicles.

Files are told apart by extension (``.yaml`` ours, ``.plan`` QGroundControl, ``.waypoints`` /
``.txt`` QGC WPL 110). The vehicle is reached over UDP at ``--to HOST:PORT`` (default the local
daemon's API link, 127.0.0.1:14580; instance i is 14580+i). ``validate`` needs no vehicle: it
plans the mission (``quadsitl.guidance.mission.plan_mission``) for a vehicle profile and prints
the feasibility report. Exit status 0 on success, 1 when the vehicle or file refused, 2 on
usage errors.
"""

from __future__ import annotations

import argparse
import sys

DEFAULT_TO = "127.0.0.1:14580"
DEFAULT_HOME = (47.397742, 8.545594, 488.0)  # the daemon's default home


def _addr(text: str) -> tuple[str, int]:
    text = text.removeprefix("udp://").removeprefix("udpout://").removeprefix("udp:")
    host, _, port = text.rpartition(":")
    try:
        return (host or "127.0.0.1", int(port))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}") from None


def _home(text: str) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--home must be LAT,LON,ALT, got {text!r}") from None
    return lat, lon, alt


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("mission", help="upload, download, validate and convert missions",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="mission_command", required=True, metavar="ACTION")

    def vehicle_args(q: argparse.ArgumentParser) -> None:
        q.add_argument("--to", type=_addr, default=_addr(DEFAULT_TO), metavar="HOST:PORT",
                       help=f"vehicle address (default {DEFAULT_TO}, the daemon's API link)")
        q.add_argument("--timeout", type=float, default=20.0,
                       help="seconds without progress before giving up (default 20)")
        q.add_argument("--signing-key", default=None, metavar="FILE",
                       help="sign with this MAVLink 2 key file (the daemon's --signing-key)")

    q = sub.add_parser("upload", help="upload a mission file to the vehicle")
    q.add_argument("file")
    vehicle_args(q)
    q = sub.add_parser("download", help="download the vehicle's mission into a file")
    q.add_argument("file")
    vehicle_args(q)
    q = sub.add_parser("clear", help="clear the vehicle's mission")
    vehicle_args(q)
    q = sub.add_parser("start", help="arm (unless --no-arm) and start the uploaded mission")
    q.add_argument("--no-arm", action="store_true", help="do not send the arm command first")
    q.add_argument("--detach", action="store_true",
                   help="leave once started (by default it stays, showing progress and keeping the link "
                        "alive, until the mission ends or Ctrl-C; detached, nobody sends heartbeats and "
                        "the link-loss failsafe acts after COM_DL_LOSS_T)")
    vehicle_args(q)
    q = sub.add_parser("validate", help="plan a mission file and print its feasibility report")
    q.add_argument("file")
    q.add_argument("--profile", default="iris", help="vehicle profile: builtin name or YAML (default iris)")
    q.add_argument("--cruise", type=float, default=None, metavar="M_S", help="cruise speed (default MPC_XY_CRUISE)")
    q.add_argument("--controller", choices=("pid", "gpi", "tfl", "paper"), default=None, help="controller choice (QS_CTRL; default: the parameter's default, paper: gpi trajectories, tfl paths; pid: the baseline)")
    q.add_argument("--home", type=_home, default=None, metavar="LAT,LON,ALT", help="home (default: the file's, else the daemon's)")
    q = sub.add_parser("convert", help="convert between mission file formats")
    q.add_argument("input")
    q.add_argument("output")
    q.add_argument("--home", type=_home, default=None, metavar="LAT,LON,ALT",
                   help="home written to the output (default: the input's, else the daemon's for --global)")
    q.add_argument("--global", dest="to_global", action="store_true",
                   help="write metres-from-home items as latitude/longitude (for QGC and MAVSDK .plan import)")
    p.set_defaults(func=run)


def _say(text: str) -> None:
    print(text, flush=True)


def _progress(verb: str):
    tty = sys.stdout.isatty()
    shown = [-1]

    def show(done: int, total: int) -> None:
        if not total:
            return
        if tty:
            sys.stdout.write(f"\r{verb} {done}/{total} items" + ("\n" if done == total else ""))
            sys.stdout.flush()
        elif done == total or done * 4 // total > shown[0]:  # a line per quarter when piped
            shown[0] = done * 4 // total
            print(f"{verb} {done}/{total} items", flush=True)

    return show


def run(args: argparse.Namespace) -> int:
    from mission.formats import MissionFormatError
    from quadsitl.link.signing import SigningKeyError, load_key

    try:
        args.key = load_key(args.signing_key) if getattr(args, "signing_key", None) else None
    except SigningKeyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        return _ACTIONS[args.mission_command](args)
    except MissionFormatError as exc:  # a bad file: exit 2, as every command refuses bad input
        print(f"error: {exc}", file=sys.stderr)
        return 2


def _upload(args) -> int:
    import asyncio

    from mission.client import ClientError, upload
    from mission.formats import load_mission

    m = load_mission(args.file)
    for note in m.notes:
        _say(f"note: {note}")
    host, port = args.to
    _say(f"uploading {len(m.items)} items from {args.file} to udp {host}:{port}")
    try:
        asyncio.run(upload(host, port, m.items, timeout_s=args.timeout, progress=_progress("sent"),
                           signing_key=args.key))
    except ClientError as exc:
        print(f"\nupload failed: {exc}", file=sys.stderr)
        return 1
    _say(f"uploaded {len(m.items)} items: accepted")
    return 0


def _download(args) -> int:
    import asyncio

    from mission.client import ClientError, download
    from mission.formats import MissionFile, save_mission

    host, port = args.to
    try:
        items = asyncio.run(download(host, port, timeout_s=args.timeout, progress=_progress("received"),
                                     signing_key=args.key))
    except ClientError as exc:
        print(f"download failed: {exc}", file=sys.stderr)
        return 1
    save_mission(args.file, MissionFile(items=items))  # the mission protocol carries no home
    _say(f"downloaded {len(items)} items into {args.file}")
    return 0


def _clear(args) -> int:
    import asyncio

    from mission.client import ClientError, clear

    try:
        asyncio.run(clear(*args.to, timeout_s=args.timeout, signing_key=args.key))
    except ClientError as exc:
        print(f"clear failed: {exc}", file=sys.stderr)
        return 1
    _say("mission cleared")
    return 0


def _start(args) -> int:
    import asyncio

    from mission.client import ClientError

    host, port = args.to
    try:
        return asyncio.run(_start_and_watch(host, port, args))
    except ClientError as exc:
        print(f"start failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        # the vehicle flies on; with nobody sending heartbeats its link-loss failsafe
        # (COM_DL_LOSS_T, NAV_DLL_ACT) acts after COM_DL_LOSS_T, as PX4 SITL's does
        _say("stopped watching: the vehicle flies on (link-loss failsafe after COM_DL_LOSS_T)")
        return 130


async def _start_and_watch(host: str, port: int, args) -> int:
    """Arm, start, then stay: the session's heartbeats keep the link alive while it prints
    each item reached and, once a second, the item flown, the distance to it and the mode,
    until the mission is complete, the vehicle disarms, or Ctrl-C (``--detach``: leave at once)."""
    import asyncio
    import math

    from pymavlink.dialects.v20 import common as mav

    from mission.client import ClientError, MavClient
    from mission.client.protocol import Command, Download
    from mission.geo import GeoPoint, ned_from_geodetic
    from mission.mavlink_items import GLOBAL_FRAMES, Frame
    from quadsitl.link.convert import mode_from_px4

    async with MavClient(host, port, signing_key=args.key) as c:
        target = await c.wait_vehicle(min(args.timeout, 5.0))
        items = (await c.run(Download(target=target), args.timeout)).items
        steps = [] if args.no_arm else [(mav.MAV_CMD_COMPONENT_ARM_DISARM, (1.0, math.nan), "armed")]
        for cmd, params, done in steps + [(mav.MAV_CMD_MISSION_START, (0.0, math.nan), "mission started")]:
            tr = await c.run(Command(target=target, command=cmd, params=params), args.timeout)
            if not tr.ok:
                raise ClientError(tr.error or "command failed")
            _say(done)
        if args.detach:
            return 0
        home: GeoPoint | None = None
        seq, state, mode, pos, armed_seen, last_line = 0, 0, None, None, False, -math.inf
        loop = asyncio.get_running_loop()
        silent_since = loop.time()
        while True:
            try:
                msg = await asyncio.wait_for(c._inbox.get(), 0.5)
            except TimeoutError:
                msg = None
            now = loop.time()
            if msg is not None and msg.get_srcSystem() == target[0]:
                silent_since = now
                kind = msg.get_type()
                if kind == "MISSION_ITEM_REACHED":
                    _say(f"item {msg.seq} reached")
                elif kind == "MISSION_CURRENT":
                    seq, state = msg.seq, getattr(msg, "mission_state", 0)
                elif kind == "HOME_POSITION":
                    home = GeoPoint(lat_deg=msg.latitude * 1e-7, lon_deg=msg.longitude * 1e-7, alt_amsl_m=msg.altitude * 1e-3)
                elif kind == "LOCAL_POSITION_NED":
                    pos = (msg.x, msg.y, msg.z)
                elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    m = mode_from_px4((msg.custom_mode >> 16) & 0xFF, (msg.custom_mode >> 24) & 0xFF)
                    mode = m.value if m is not None else f"custom {msg.custom_mode:#x}"
                    armed = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
                    if armed:
                        armed_seen = True
                    elif armed_seen:
                        _say(f"disarmed (mode {mode}): done")
                        return 0
            if state == mav.MISSION_STATE_COMPLETE:
                _say("mission complete")
                return 0
            if now - silent_since > args.timeout:
                raise ClientError(f"vehicle silent for {args.timeout:g} s")
            if now - last_line >= 1.0 and pos is not None:
                last_line = now
                it = items[seq] if 0 <= seq < len(items) else None
                dist = ""
                if it is not None and it.frame == Frame.LOCAL_NED:
                    dist = f", {math.dist(pos, it.local_ned_m):.1f} m to it"
                elif it is not None and it.frame in GLOBAL_FRAMES and it.has_position and home is not None:
                    n, e, _ = ned_from_geodetic(it.lat_deg, it.lon_deg, home.alt_amsl_m, home)
                    dist = f", {math.hypot(pos[0] - n, pos[1] - e):.1f} m to it"
                name = it.name if it is not None else "-"
                _say(f"item {seq}/{len(items)} {name}{dist}, mode {mode}, alt {-pos[2]:.1f} m")


def _validate(args) -> int:
    from firmware_sim.profile import load_vehicle_profile
    from mission.formats import load_mission
    from mission.geo import GeoPoint
    from qsconfig import SchemaError
    from quadsitl.guidance.mission import MissionParams, PlanError, limits_from_model, plan_mission
    from quadsitl.params import ParamTable
    from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

    m = load_mission(args.file)
    try:
        model = vehicle_model_from_profile(load_vehicle_profile(args.profile))
    except SchemaError as exc:
        print(f"error: vehicle profile: {exc}", file=sys.stderr)
        return 2
    home = GeoPoint(**dict(zip(("lat_deg", "lon_deg", "alt_amsl_m"), args.home))) if args.home else (m.home or GeoPoint(
        lat_deg=DEFAULT_HOME[0], lon_deg=DEFAULT_HOME[1], alt_amsl_m=DEFAULT_HOME[2]))
    override = {}
    if args.cruise is not None:
        override["cruise_speed_m_s"] = args.cruise
    if args.controller is not None:
        override["controller"] = args.controller
    params = MissionParams.from_params(ParamTable().get, **override)
    for note in m.notes:
        _say(f"note: {note}")
    try:
        plan = plan_mission(m.items, home=home, limits=limits_from_model(model), params=params)
    except PlanError as exc:
        _say(f"{args.file}: {len(m.items)} items: NOT FLYABLE: {exc}")
        return 1
    _say(f"{args.file}: {len(m.items)} items, vehicle {args.profile} ({model.mass_kg:g} kg, "
         f"{model.max_total_thrust_n:.1f} N max thrust, tilt ≤ {model.max_tilt_rad * 57.29578:.0f}°)")
    for line in plan.report.lines():
        _say(f"  {line}")
    _say("  flyable" + (" after the slow-downs above" if plan.report.notes else ""))
    return 0


def _convert(args) -> int:
    import dataclasses

    from mission.formats import load_mission, save_mission
    from mission.formats.common import local_items, to_global
    from mission.geo import GeoPoint

    m = load_mission(args.input)
    if args.home:
        m = dataclasses.replace(m, home=GeoPoint(lat_deg=args.home[0], lon_deg=args.home[1], alt_amsl_m=args.home[2]))
    for note in m.notes:
        _say(f"note: {note}")
    if args.to_global:
        home = m.home or GeoPoint(lat_deg=DEFAULT_HOME[0], lon_deg=DEFAULT_HOME[1], alt_amsl_m=DEFAULT_HOME[2])
        m = to_global(m, home)
        _say(f"positions converted to latitude/longitude about home {home.lat_deg:.7f}, {home.lon_deg:.7f}")
    elif args.output.endswith(".plan") and local_items(m):
        _say(f"note: items {', '.join(map(str, local_items(m)))} are in metres from home (LOCAL_NED); QGroundControl "
             "and MAVSDK read .plan positions as degrees: use --global for them")
    save_mission(args.output, m)
    _say(f"converted {len(m.items)} items: {args.input} → {args.output}")
    return 0


_ACTIONS = {"upload": _upload, "download": _download, "clear": _clear, "start": _start,
            "validate": _validate, "convert": _convert}
