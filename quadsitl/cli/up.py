"""``quadsitl up``: start the SITL daemon (a MAVLink 2 vehicle on UDP, PX4 port layout)."""

from __future__ import annotations

import argparse


def _home(text: str):
    from mission.geo import GeoPoint

    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"--home must be LAT,LON,ALT, got {text!r}")
    try:
        lat, lon, alt = (float(p) for p in parts)
        return GeoPoint(lat_deg=lat, lon_deg=lon, alt_amsl_m=alt)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--home {text!r}: {exc}") from None


def _speed(text: str):
    from quadsitl.runtime.clock import parse_speed

    try:
        return parse_speed(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _addr(text: str) -> tuple[str, int]:
    """HOST:PORT, the host resolved once here (a datagram send must never wait on DNS)."""
    import socket

    host, _, port = text.rpartition(":")
    try:
        port_n = int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}") from None
    if not 0 < port_n < 65536:
        raise argparse.ArgumentTypeError(f"port out of range in {text!r}")
    try:
        ip = socket.gethostbyname(host or "127.0.0.1")
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"cannot resolve {host!r}: {exc}") from None
    return (ip, port_n)


def _loopback(host: str) -> bool:
    import ipaddress
    import socket

    try:
        return ipaddress.ip_address(socket.gethostbyname(host)).is_loopback
    except (OSError, ValueError):
        return False


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("up", help="start the SITL daemon (MAVLink 2 over UDP)",
                              description=__doc__)
    p.add_argument("--profile", default="iris", help="vehicle profile: builtin name or YAML path (default iris)")
    p.add_argument("--speed", type=_speed, default=1.0, metavar="1|N|max",
                   help="simulated seconds per wall second, or max (default 1)")
    p.add_argument("--instance", type=int, default=0, help="instance i: ports 18570+i/14580+i, system id 1+i")
    p.add_argument("--home", type=_home, default=None, metavar="LAT,LON,ALT",
                   help="home position (default 47.397742,8.545594,488.0)")
    p.add_argument("--bind", default="127.0.0.1", help="address to bind (0.0.0.0 in containers)")
    p.add_argument("--state-dir", default=None, help="directory keeping parameters and the mission")
    p.add_argument("--log-level", default="INFO", choices=["DEBUG", "INFO", "WARNING", "ERROR"])
    p.add_argument("--sysid", type=int, default=None, help="MAVLink system id (default 1+instance)")
    p.add_argument("--seed", type=int, default=1, help="simulator noise seed")
    p.add_argument("--position-source", choices=["gps", "mocap"], default=None,
                   help="position fixes from GPS or motion capture (default: the profile's); GPI "
                        "feeds back raw position measurements and wants mocap-grade fixes")
    p.add_argument("--gcs-target", type=_addr, action="append", default=None, metavar="HOST:PORT",
                   help="boot-time send target of the GCS link (repeatable; default 127.0.0.1:14550)")
    p.add_argument("--api-target", type=_addr, action="append", default=None, metavar="HOST:PORT",
                   help="boot-time send target of the API link (repeatable; default 127.0.0.1:14540+i)")
    p.add_argument("--no-boot-targets", action="store_true",
                   help="send only to peers that talk first (parallel tests)")
    p.add_argument("--rrd", default=None, metavar="FILE.rrd", help="record the flight to a rerun file")
    p.add_argument("--rerun", nargs="?", const="", default=None, metavar="URL",
                   help="stream the flight live to a rerun viewer (spawned if a display exists, "
                        "or the viewer at URL)")
    p.add_argument("--tlog", default=None, metavar="FILE.tlog", help="telemetry log of all MAVLink traffic")
    p.add_argument("--duration", type=float, default=None, help="stop after this many simulated seconds")
    p.add_argument("--world", default=None, metavar="FILE.yaml",
                   help="world file: wind, faults and sensor-noise scale (scenario format's sections)")
    p.add_argument("--signing-key", default=None, metavar="FILE",
                   help="MAVLink 2 signing key (64 hex characters; make one with 'quadsitl key new FILE'): "
                        "commands, mission and parameter writes, offboard setpoints run only when signed "
                        "with it, and the vehicle signs what it sends")
    p.add_argument("--signing-required", choices=["changes", "all"], default="changes",
                   help="with a key: what must be signed (default changes: reading telemetry, parameters "
                        "and the mission stays open; all: every message)")
    p.add_argument("--insecure-no-signing", action="store_true",
                   help="allow binding a non-loopback address without --signing-key (anyone who can "
                        "reach the port can then fly the vehicle)")
    p.set_defaults(func=run)


def run(args) -> int:
    import asyncio
    import logging
    import sys
    from pathlib import Path

    from qsconfig import SchemaError
    from quadsitl.link.endpoint import px4_boot_targets
    from quadsitl.link.signing import SigningKeyError
    from quadsitl.runtime.daemon import DaemonConfig, serve

    logging.basicConfig(level=getattr(logging, args.log_level), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    if not 0 <= args.instance <= 999:
        print("error: --instance must be in 0..999", file=sys.stderr)
        return 2
    if args.signing_key is None and not args.insecure_no_signing and not _loopback(args.bind):
        print(f"error: --bind {args.bind} reaches beyond this machine: give --signing-key FILE "
              "(quadsitl key new FILE) or, knowingly, --insecure-no-signing", file=sys.stderr)
        return 2
    gcs_default, api_default = px4_boot_targets(args.instance)
    if args.no_boot_targets:
        targets = ((), ())
    else:
        targets = (tuple(args.gcs_target or gcs_default), tuple(args.api_target or api_default))
    cfg = DaemonConfig(
        profile=args.profile, speed=args.speed, instance=args.instance, bind=args.bind,
        state_dir=Path(args.state_dir) if args.state_dir else None, system_id=args.sysid,
        boot_targets=targets, seed=args.seed, rrd=Path(args.rrd) if args.rrd else None,
        tlog=Path(args.tlog) if args.tlog else None, duration_s=args.duration,
        position_source=args.position_source, world=Path(args.world) if args.world else None,
        rerun_live=args.rerun is not None, rerun_url=args.rerun or None,
        signing_key=Path(args.signing_key) if args.signing_key else None,
        signing_required=args.signing_required,
    )
    if args.home is not None:
        cfg.home = args.home
    try:
        asyncio.run(serve(cfg))
    except SigningKeyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SchemaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc} (is another instance using these ports? try --instance)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        pass
    return 0
