"""Start ``quadsitl up`` as a subprocess for peer tests, and stop it (bounded waits)."""

from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

GCS_BASE, API_BASE = 18570, 14580
LINK_INSTANCES = range(10, 30)  # LINK's share of the port space (TEAM.md)


def _ports_free(instance: int) -> bool:
    for port in (GCS_BASE + instance, API_BASE + instance):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
        finally:
            s.close()
    return True


class DaemonProcess:
    def __init__(self, instance: int, speed: str = "5", *, state_dir: Path | None = None, extra: list[str] | None = None,
                 boot_targets: bool = False) -> None:
        self.instance = instance
        self.gcs_port = GCS_BASE + instance
        self.api_port = API_BASE + instance
        self.sysid = 1 + instance
        cmd = [sys.executable, "-m", "quadsitl.cli", "up", "--instance", str(instance), "--speed", speed,
               "--log-level", "WARNING"]
        if not boot_targets:
            cmd.append("--no-boot-targets")
        if state_dir is not None:
            cmd += ["--state-dir", str(state_dir)]
        cmd += extra or []
        self.cmd = cmd
        self.proc: subprocess.Popen | None = None
        self.output: list[str] = []

    def start(self, timeout_s: float = 30.0, attempts: int = 3) -> DaemonProcess:
        """Start and wait for "ready"; if the ports are taken (the same test run twice at
        once), move to a free instance of the same range and try again."""
        for attempt in range(attempts):
            try:
                return self._start(timeout_s)
            except RuntimeError as exc:
                if "Address already in use" not in str(exc) or attempt == attempts - 1:
                    raise
                free = [i for i in LINK_INSTANCES if i != self.instance and _ports_free(i)]
                if not free:
                    raise
                self._set_instance(free[(self.instance + attempt) % len(free)])
                self.output.clear()
        raise AssertionError("unreachable")

    def _set_instance(self, instance: int) -> None:
        self.instance = instance
        self.gcs_port = GCS_BASE + instance
        self.api_port = API_BASE + instance
        self.sysid = 1 + instance
        self.cmd[self.cmd.index("--instance") + 1] = str(instance)

    def _start(self, timeout_s: float) -> DaemonProcess:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        deadline = time.monotonic() + timeout_s
        assert self.proc.stdout is not None
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.output.append(line)
            if line.strip() == "ready":
                return self
        self.stop()
        raise RuntimeError("daemon did not start:\n" + "".join(self.output))

    def stop(self, timeout_s: float = 10.0, sig: int = signal.SIGTERM) -> int | None:
        p = self.proc
        if p is None:
            return None
        if p.poll() is None:
            p.send_signal(sig)
            try:
                p.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
        if p.stdout:
            self.output += p.stdout.readlines()
        return p.returncode

    def __enter__(self) -> DaemonProcess:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def bytes_back(port: int, datagrams: list[bytes], listen_s: float = 1.5, *, enough: int | None = None) -> int:
    """Bytes that come back to a fresh source address for ``datagrams`` within ``listen_s``
    (what a spoofed source would reflect onto its victim); with ``enough``, the count as soon
    as it exceeds that."""
    return bytes_back_each(port, [datagrams], listen_s, enough=enough)[0]


def bytes_back_each(port: int, probes: list[list[bytes]], listen_s: float = 1.5, *,
                    enough: int | None = None) -> list[int]:
    """``bytes_back`` for several probes at once, each from its own fresh source address,
    listened to over the same ``listen_s`` window."""
    socks = []
    try:
        for datagrams in probes:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            socks.append(s)
            s.bind(("127.0.0.1", 0))
            s.setblocking(False)
            for d in datagrams:
                s.sendto(d, ("127.0.0.1", port))
        got, end = [0] * len(socks), time.monotonic() + listen_s
        while (now := time.monotonic()) < end:
            if enough is not None and all(g > enough for g in got):
                break
            ready, _, _ = select.select(socks, [], [], min(0.05, end - now))
            for s in ready:
                got[socks.index(s)] += len(s.recv(65536))
        return got
    finally:
        for s in socks:
            s.close()
