"""The SITL daemon: the embedded simulator flown by the commander, served over MAVLink/UDP.

``async with Daemon(config) as d: await d.run()`` — an asyncio TaskGroup runs the simulation
loop (paced by ``runtime.clock.Pacer``) and a housekeeping loop (peer expiry, real-time
factor, state saving). The simulation runs in chunks of simulated time; between chunks it
awaits, so the sockets are served, and it processes at most a bounded number of queued
datagrams per chunk, so a flood of traffic cannot stall the control loop either. At
``--speed max`` each chunk is followed by a zero-length sleep, its only yield.

Per chunk: drain datagrams → ``LinkCore.receive`` (and tell the endpoint what each datagram
proved about its source: peer admission); step the simulator (the commander is the
runtime's SetpointSource; its ``update`` and the telemetry view run as a 50 Hz observer);
the streams, sampled in simulated time by an observer after it; at the chunk's end all that is
queued and ``LinkCore.tick_services`` → every peer, frames joined (``UdpEndpoint.send``).

The vehicle is built in ``runtime/wiring.py`` (simulator, stack, controllers, commander); the
50 Hz observer and the telemetry view are ``runtime/observer.py``. This module is the loop,
the network and the durable state.

State (parameters, mission, signing timestamps) is written by a ``persistence.DurableWriter`` on its
own thread; the link core holds each acknowledgement until the write it reports is done
(``LinkCore.durable``), picked up at the next chunk or on the writer's wake-up.
"""

from __future__ import annotations

import asyncio
import gc
import logging
import math
import signal
import sys
from dataclasses import dataclass, field
from pathlib import Path

from mission.geo import GeoPoint
from quadsitl.commander.state import Severity
from quadsitl.link import convert
from quadsitl.link.codec import M
from quadsitl.link.core import Admission, LinkCore
from quadsitl.link.endpoint import Addr, UdpEndpoint, px4_boot_targets, px4_ports
from quadsitl.link.signing import Verifier, load_key, write_key
from quadsitl.params import ParamTable
from quadsitl.runtime.clock import Pacer, Stopwatch, unix_time_s
from quadsitl.runtime.failure_injection import FailureInjector
from quadsitl.runtime.observer import OBSERVER_PERIOD_US, Observer
from quadsitl.runtime.persistence import DurableWriter, StateStore
from quadsitl.runtime.planner import PlannerWorker, PlanningDesk
from quadsitl.runtime.wiring import build_vehicle

log = logging.getLogger("quadsitl.daemon")

DATAGRAMS_PER_CHUNK = 256
NETWORK_BUDGET_S = 0.002  # wall time for datagrams at a chunk's start; the slack before a deadline is theirs too
MAX_CATCH_UP_S = 0.5
# --speed max: simulated time per chunk (the streams run inside it: this sets how often the sockets
# are served; 0.1 s is under 1 ms of wall time at 150x); while a peer talks (a datagram served in
# the last TALK_WINDOW_S of wall time), short chunks, so an upload's round trips stay quick.
MAX_SPEED_CHUNK_US = 100_000
MAX_SPEED_TALK_CHUNK_US = 20_000
TALK_WINDOW_S = 0.05
LATE_REPORT_S = 5.0  # a STATUSTEXT on missed deadlines at most this often (SYS_STATUS says it each second)


@dataclass
class DaemonConfig:
    profile: str = "iris"
    speed: float | None = 1.0  # None: as fast as possible
    instance: int = 0
    home: GeoPoint = field(default_factory=lambda: GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0))
    bind: str = "127.0.0.1"
    state_dir: Path | None = None
    system_id: int | None = None  # default 1 + instance
    boot_targets: tuple[tuple[Addr, ...], tuple[Addr, ...]] | None = None  # None: PX4 defaults
    seed: int = 1
    rrd: Path | None = None
    rerun_live: bool = False  # stream to a rerun viewer
    rerun_url: str | None = None
    tlog: Path | None = None
    duration_s: float | None = None  # stop after this much simulated time (benchmarks)
    peer_timeout_s: float = 10.0
    position_source: str | None = None  # "gps" | "mocap"; None: the profile's
    world: Path | None = None  # world file (quadsitl.world): wind, faults, noise scale
    signing_key: Path | None = None  # MAVLink 2 signing key file (64 hex characters)
    signing_required: str = "changes"  # "changes" | "all": what must be signed, with a key


class Daemon:
    def __init__(self, cfg: DaemonConfig, *, params: ParamTable | None = None) -> None:
        self.cfg = cfg
        self.system_id = cfg.system_id or (1 + cfg.instance)
        self.params = params if params is not None else ParamTable()
        self.store = StateStore(cfg.state_dir) if cfg.state_dir else None
        self.warnings: list[str] = []
        stored_mission = ()
        if self.store:
            self.warnings += self.store.load_params(self.params)
            stored_mission, w = self.store.load_mission()
            self.warnings += w
        self.verifier = self._load_signing()  # a bad key stops here, before anything is built
        # The planner's worker process starts before the vehicle is built: its interpreter and
        # imports (about a second) run on the other core while this one builds the vehicle,
        # instead of after it (__aenter__ waits for it to be warm).
        worker = PlannerWorker()
        try:
            self.es, self.commander, self.model, self.sim_world, built = build_vehicle(cfg, self.params)
        except BaseException:
            worker.close()
            raise
        self._worker: PlannerWorker | None = worker
        if self.model is None:  # no plans to make
            worker.close()
            self._worker = None
        self.warnings += [f"Param refused at boot: {w}" for w in built]
        self.fix_kind = self.es.sim.sensors.fix_cfg.kind
        if stored_mission:
            self.commander.set_mission(stored_mission, 0)
        self.observer = Observer(self.es, self.commander, self.params, self.model, self.fix_kind,
                                 self.sim_world, cfg.home)
        self.view = self.observer.view
        self._loop: asyncio.AbstractEventLoop | None = None
        # the writer keeps the state directory and, with a key, the key file a SETUP_SIGNING renews
        self.writer = DurableWriter(on_done=self._writer_done) if self.store or self.verifier else None
        self.link = LinkCore(self.view, self.params, system_id=self.system_id,
                             on_param=self._param_changed, verifier=self.verifier,
                             signing_required=cfg.signing_required,
                             persist=self._persist if self.store else None,
                             on_signing_key=self._signing_key_changed)
        # --speed max: until the real-time factor is measured, assume a fast one (a link-loss
        # timer that is too long is harmless, one that is too short lands the vehicle)
        self.link.time_scale = cfg.speed or 100.0
        self.link.event_hook = self._on_event
        if built:
            self.link.state_changed("params")  # the gains reset at boot are saved
        # MAV_CMD_INJECT_FAILURE acts on the simulated hardware (runtime/failure_injection.py)
        self.failures = FailureInjector(self.es.sim, self.params, say=self.commander.say)
        self.link.commands.handlers[M.MAV_CMD_INJECT_FAILURE] = self.failures.on_command
        # The simulator's truth, for test and analysis peers (off unless a peer asks for it with
        # SET_MESSAGE_INTERVAL / REQUEST_MESSAGE): it goes out on the wire, the stack never sees it.
        self.link.streams.add_stream(M.MAVLINK_MSG_ID_SIM_STATE, self._sim_state)
        self._last_mode = self.commander.mode
        gcs_port, api_port = px4_ports(cfg.instance)
        gcs_t, api_t = cfg.boot_targets if cfg.boot_targets is not None else px4_boot_targets(cfg.instance)
        self.endpoint = UdpEndpoint(cfg.bind, [("gcs", gcs_port, gcs_t), ("api", api_port, api_t)],
                                    peer_timeout_s=cfg.peer_timeout_s)
        self.pacer = Pacer(cfg.speed)
        self._wake = asyncio.Event()
        self.endpoint.on_datagram = self._wake.set
        self._stop = asyncio.Event()
        self._rtf = cfg.speed or 1.0
        self._rtf_measured = False
        self._busy_s = 0.0
        self.chunks = 0
        self.wall = Stopwatch()
        self.tlog = None
        self.rerun = None
        self._last_thrust_n = 0.0
        self.planning: PlanningDesk | None = None  # started with the daemon (__aenter__)
        self._misses_told = 0
        self._late_told_s = -math.inf
        self._late_max_ms = 0.0  # largest lateness since the last STATUSTEXT about it
        self._outbox: list[bytes] = []  # telemetry frames of the chunk under way
        self._served_wall_s = -math.inf  # wall time a datagram was last served
        self.es.add_observer(OBSERVER_PERIOD_US, self.observer.observe)
        for w in self.warnings:
            log.warning("%s", w)
            self.commander.say(Severity.WARNING, w[-120:])

    # ---------------------------------------------------------------- callbacks
    def _on_event(self, ev, t_us: int) -> None:
        from quadsitl.commander.state import StatusText

        if isinstance(ev, StatusText):
            level = logging.WARNING if ev.severity <= Severity.WARNING else logging.INFO
            log.log(level, "t=%.2f s %s", t_us * 1e-6, ev.text)
            if self.rerun is not None:
                try:
                    self.rerun.text(t_us, ev.text, "WARN" if ev.severity <= Severity.WARNING else "INFO")
                    if self.commander.mode is not self._last_mode:
                        self._last_mode = self.commander.mode
                        self.rerun.mode(t_us, self.commander.mode.value)
                except Exception:  # noqa: BLE001, S110 - logging must never stop the vehicle
                    pass

    def _sim_state(self, t_us: int):
        tr = self.es.truth
        return convert.sim_state(tr.pos_ned_m, tr.vel_ned_m_s, tr.q_ned_frd, self.cfg.home)

    # ---------------------------------------------------------------- durable state
    def _load_signing(self) -> Verifier | None:
        if self.cfg.signing_key is None:
            return None
        key = load_key(self.cfg.signing_key)  # SigningKeyError: a clear message for the CLI
        streams, floor = {}, 0
        if self.store:
            data, w = self.store.load_signing()
            self.warnings += w
            if data is not None:
                try:
                    streams, floor = Verifier.from_mapping(data)
                except ValueError as exc:
                    self.warnings.append(f"{self.store.dir}: signing state unusable ({exc}); "
                                         "only frames newer than now are accepted")
        return Verifier(key, unix_time_s, streams=streams, floor=floor)

    def _writer_done(self) -> None:  # on the writer's thread
        loop = self._loop
        if loop is not None and not loop.is_closed():
            loop.call_soon_threadsafe(self._wake.set)

    def _persist(self, kind: str, version: int) -> None:
        """Hand a snapshot of ``kind`` to the writer (a copy taken now, written on its thread)."""
        store = self.store
        if kind == "params":
            values = self.params.to_mapping()
            self.writer.submit(kind, version, lambda: store.save_params(values))
        elif kind == "mission":
            items = self.link.mission.items  # the tuple just accepted (immutable)
            self.writer.submit(kind, version, lambda: store.save_mission(items))

    def _persist_signing(self, force: bool = False) -> None:
        v = self.verifier
        if v is None or self.store is None or not (v.changed or force):
            return
        v.changed = v.new_stream = False
        snapshot, store = v.to_mapping(), self.store
        self.writer.submit("signing", 0, lambda: store.save_signing(snapshot))

    def _signing_key_changed(self, key: bytes) -> None:
        path = self.cfg.signing_key
        if path is not None:
            self.writer.submit("key", 0, lambda: write_key(path, key, exclusive=False))

    def _collect_durable(self, t_us: int) -> list[bytes]:
        if self.writer is None:
            return []
        out: list[bytes] = []
        for kind, version, error in self.writer.completed():
            if error is not None:
                log.error("could not save %s: %s", kind, error)
                self.commander.say(Severity.CRITICAL, f"Could not save {kind}: {error}")
            if kind in self.link.versions:
                out += self.link.durable(kind, version, error is None, t_us)
        return out

    def _param_changed(self, name: str, value: float) -> None:
        self.observer.on_param(name, value)  # ParamError refuses the value
        if self.rerun is not None:  # the tlog has the PARAM_SET itself
            try:
                self.rerun.text(self.es.t_us, f"param {name} = {value:g}", "INFO")
            except Exception:  # noqa: BLE001, S110 - logging must never stop the vehicle
                pass

    def _announce_params(self) -> None:
        """PARAM_VALUE for each parameter the vehicle changed itself (as PX4 broadcasts)."""
        names, self.observer.announce = self.observer.announce, []
        msgs = [self.link.params.value_msg(self.params.index_of(n)) for n in names]
        self.link.state_changed("params")  # persisted like a change from a peer
        self._send(self.link.encode(msgs))

    # ---------------------------------------------------------------- deadlines
    def _report_lateness(self) -> None:
        """Deadline misses told as they happen: SYS_STATUS each second, a STATUSTEXT at most
        every LATE_REPORT_S."""
        p = self.pacer
        v = self.view
        v.deadline_misses = p.missed_deadlines
        v.recent_lateness_ms = p.take_window() * 1e3
        self._late_max_ms = max(self._late_max_ms, v.recent_lateness_ms)
        now = self.wall.elapsed_s()
        if p.missed_deadlines > self._misses_told and now - self._late_told_s >= LATE_REPORT_S:
            self.commander.say(Severity.WARNING, f"Loop late: {p.missed_deadlines - self._misses_told} misses, "
                                                 f"max {self._late_max_ms:.1f} ms")
            self._misses_told = p.missed_deadlines
            self._late_told_s = now
            self._late_max_ms = 0.0

    # ---------------------------------------------------------------- lifecycle
    async def __aenter__(self) -> Daemon:
        self._loop = asyncio.get_running_loop()
        if self._worker is not None:  # there is a model
            # plans are made at upload, in a worker process; the mission start flies them
            self.planning = PlanningDesk(self.commander, self.link, self._worker)
            self.link.mission.check = self.planning.check
            self.commander.handoff.off_loop = True
            try:
                # "ready" means ready for a mission: a client gives the final ACK a few
                # seconds (MAVSDK 2.5 s), and a cold worker takes longer to start than that
                await asyncio.wait_for(asyncio.wrap_future(self.planning.worker.warm), 120.0)
            except Exception as exc:  # noqa: BLE001 - uploads then wait for it (or are refused)
                log.warning("mission planner worker not ready: %s", exc)
        await self.endpoint.start()
        if self.cfg.tlog:
            from quadsitl.log.tlog import TlogWriter

            self.tlog = TlogWriter(self.cfg.tlog)
        if self.cfg.rrd or self.cfg.rerun_live:
            self._start_rerun()
        return self

    async def __aexit__(self, *exc) -> None:
        self.endpoint.close()
        if self.planning is not None:
            self.planning.worker.close()
        self.save_state()
        if self.tlog is not None:
            self.tlog.close()
        if self.rerun is not None:
            try:
                self.rerun.close()
            except Exception as err:  # noqa: BLE001
                log.warning("rerun close failed: %s", err)

    def _start_rerun(self) -> None:
        cfg = self.cfg
        try:
            from quadsitl.log.rerun_log import daemon_logger

            self.rerun = daemon_logger(self.model, self.es, rrd_path=cfg.rrd, live=cfg.rerun_live, url=cfg.rerun_url)
        except ImportError as exc:
            log.warning("rerun logging unavailable: %s", exc)
        except Exception as exc:  # noqa: BLE001 - logging must never stop the vehicle
            log.warning("rerun logging disabled: %s", exc)
            self.rerun = None

    def save_state(self) -> None:
        """At exit: what is pending written (the writer does not wait out its interval)."""
        if self.writer is not None:
            self._persist_signing(force=True)
            self.writer.close()

    def stop(self) -> None:
        self._stop.set()

    def describe(self) -> list[str]:
        lines = []
        for link in self.endpoint.links:
            sends = ", ".join(f"{h}:{p}" for h, p in link.boot_targets) or "nobody until a peer talks"
            lines.append(f"{link.name} link: listening on udp {self.cfg.bind}:{link.port}, sending to {sends} and every peer")
        speed = "max" if self.cfg.speed is None else f"{self.cfg.speed:g}x"
        lines.append(f"system id {self.system_id}, profile {self.cfg.profile}, speed {speed}, "
                     f"controllers {', '.join(self.es.stack.controllers)} (QS_CTRL {self.params.controller_choice()}), home {self.cfg.home.lat_deg:.6f},{self.cfg.home.lon_deg:.6f},{self.cfg.home.alt_amsl_m:.1f}")
        return lines

    async def run(self) -> None:
        # What exists now (modules, codec tables, the vehicle) lives as long as the daemon:
        # freeze it out of the collector's sight, so a full collection only scans what the
        # flight allocated since. Full passes over the start-up heap stalled the paced loop
        # for 40-75 ms, each a burst of missed deadlines (bench/bench_daemon.py at --speed 1).
        gc.collect()
        gc.freeze()
        self.es.add_observer(OBSERVER_PERIOD_US, self._telemetry)  # streams in simulated time, after the view
        try:
            async with asyncio.TaskGroup() as tg:
                sim = tg.create_task(self._sim_loop())
                house = tg.create_task(self._housekeeping())
                await self._stop.wait()
                sim.cancel()
                house.cancel()
        finally:
            gc.unfreeze()  # an in-process caller (a test) gets its collector back as it was

    # ---------------------------------------------------------------- loops
    def _chunk_us(self) -> int:
        speed = self.cfg.speed
        if speed is None:
            return MAX_SPEED_CHUNK_US
        return int(min(50_000, max(10_000, 10_000 * speed)) // 1000 * 1000)

    def _telemetry(self, es) -> None:
        """The streams due now, queued for the chunk's end (an observer of the simulation)."""
        self._outbox += self.link.tick_streams(es.t_us)

    def _serve_network(self, t_us: int, budget_s: float = NETWORK_BUDGET_S) -> None:
        """Queued datagrams, for at most ``budget_s`` of wall time (a flood waits in the bounded
        queues, it does not make the next chunk late)."""
        link = self.link
        endpoint = self.endpoint
        out: list[bytes] = self._collect_durable(t_us)
        if self.planning is not None:
            out += self.planning.service(t_us, self.pacer.wall_s)
        stop_s = self.pacer.wall_s() + budget_s
        served = 0
        while served < DATAGRAMS_PER_CHUNK and self.pacer.wall_s() < stop_s:
            batch = endpoint.drain(8)
            if not batch:
                break
            served += len(batch)
            for data, addr, name in batch:
                if self.tlog is not None:
                    self.tlog.write_datagram(data)
                try:
                    replies = link.receive(data, t_us, (name, addr))
                except Exception as exc:
                    log.exception("error handling a datagram: %s", exc)
                    continue
                if link.last_admission is not Admission.NONE:
                    # admitted before its replies go out: a HEARTBEAT's source hears the answer
                    level = link.last_admission
                    endpoint.heard(name, addr, len(data), level >= Admission.ADMIT, level is Admission.SIGNED)
                out += replies
        if served:
            self._served_wall_s = stop_s - budget_s
        if self.verifier is not None and self.verifier.new_stream:
            self._persist_signing()  # a new stream is saved at once; the rest once a second
        self._send(out)

    def _send(self, out: list[bytes]) -> None:
        if not out:
            return
        if self.tlog is not None:
            for d in out:
                self.tlog.write(d)
        self.endpoint.send(out)

    async def _sim_loop(self) -> None:
        es = self.es
        chunk = self._chunk_us()
        end_us = None if self.cfg.duration_s is None else int(self.cfg.duration_s * 1e6)
        self.pacer.reanchor(es.t_us)
        while not self._stop.is_set():
            t0 = es.t_us
            self._serve_network(t0)
            while self.cfg.speed is None and self.planning is not None and self.planning.pending and not self._stop.is_set():
                # lockstep: simulated time waits for the worker (runs repeat bit for bit)
                await asyncio.sleep(0.002)
                self._serve_network(t0)
            w0 = self.pacer.wall_s()
            talking = self.cfg.speed is None and w0 - self._served_wall_s < TALK_WINDOW_S
            es.run_until(t0 + (MAX_SPEED_TALK_CHUNK_US if talking else chunk))
            self._busy_s += self.pacer.wall_s() - w0
            out, self._outbox = self._outbox, []
            self._send(out + self.link.tick_services(es.t_us))
            if self.observer.announce:
                self._announce_params()
            self.chunks += 1
            if end_us is not None and es.t_us >= end_us:
                self._stop.set()
                return
            delay = self.pacer.delay_s(es.t_us)
            if delay <= 0.0:
                if self.pacer.wall_s() - self.pacer.deadline_s(es.t_us) > MAX_CATCH_UP_S:
                    # far behind (the machine was busy): resume from now instead of racing
                    # to catch up, which would starve the sockets for as long again
                    self.pacer.reanchor(es.t_us)
                await asyncio.sleep(0)  # let the loop read the sockets between chunks
                continue
            # Ahead of the wall clock: wait, but wake for incoming datagrams so a peer's
            # request is answered within a fraction of a millisecond, not a chunk later.
            while delay > 0.0 and not self._stop.is_set():
                self._wake.clear()
                if not self.endpoint.pending():
                    try:
                        await asyncio.wait_for(self._wake.wait(), delay)
                    except TimeoutError:
                        pass
                self._serve_network(es.t_us, max(NETWORK_BUDGET_S, delay - 0.001))
                delay = self.pacer.deadline_s(es.t_us) - self.pacer.wall_s()

    async def _housekeeping(self) -> None:
        last_sim, last_wall = self.es.t_us, self.wall.elapsed_s()
        while True:
            await asyncio.sleep(0.25 if not self._rtf_measured else 1.0)
            for name, addr in self.endpoint.new_peers:
                log.info("%s link: new peer %s:%d", name, *addr)
            self.endpoint.new_peers.clear()
            for name, addr in self.endpoint.expire_peers():
                log.info("%s link: peer %s:%d silent, dropped", name, *addr)
            now_sim, now_wall = self.es.t_us, self.wall.elapsed_s()
            if now_wall > last_wall:
                rtf = (now_sim - last_sim) * 1e-6 / (now_wall - last_wall)
                self._rtf = 0.7 * self._rtf + 0.3 * rtf if self._rtf_measured else rtf
                self._rtf_measured = True
                self.view.load = min(1.0, self._busy_s / (now_wall - last_wall))
            self._report_lateness()
            self._busy_s = 0.0
            last_sim, last_wall = now_sim, now_wall
            if self.cfg.speed is None:
                self.link.time_scale = max(self._rtf, 0.1)
            self._persist_signing()

    @property
    def real_time_factor(self) -> float:
        return self._rtf


def install_signal_handlers(daemon: Daemon) -> None:
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            loop.add_signal_handler(sig, daemon.stop)
        except (NotImplementedError, RuntimeError):  # pragma: no cover - non-POSIX
            signal.signal(sig, lambda *_: daemon.stop())


async def serve(cfg: DaemonConfig, *, out=sys.stdout) -> Daemon:
    async with Daemon(cfg) as daemon:
        install_signal_handlers(daemon)
        for line in daemon.describe():
            print(line, file=out, flush=True)
        print("ready", file=out, flush=True)
        await daemon.run()
    wall = daemon.wall.elapsed_s()
    print(f"stopped at t={daemon.es.t_us * 1e-6:.1f} s simulated after {wall:.1f} s wall "
          f"(real-time factor {daemon.es.t_us * 1e-6 / max(wall, 1e-9):.2f}), "
          f"deadline misses {daemon.pacer.missed_deadlines} (max lateness {daemon.pacer.max_lateness_s * 1e3:.1f} ms), "
          f"link {daemon.link.stats.as_dict()}, queue overflow {daemon.endpoint.overflow}, "
          f"peers evicted {daemon.endpoint.evicted}, oversized {daemon.endpoint.oversized}, "
          f"withheld from pending peers {daemon.endpoint.withheld}"
          + (f", state writes {daemon.writer.writes} for {daemon.writer.submitted} changes" if daemon.writer else ""),
          file=out, flush=True)
    return daemon
