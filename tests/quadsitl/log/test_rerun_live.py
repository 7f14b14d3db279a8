"""The README's ``quadsitl up --rerun``: live to a rerun viewer.

Without a display (here, and in CI) ``--rerun`` spawns no viewer and streams over gRPC to one
at the given URL (default 127.0.0.1:9876). The viewer's place is taken by the ``rerun`` binary
itself as a headless sink (``rerun --serve-grpc --save FILE``: it receives what a viewer would
and writes it to a file); the daemon is the README's command with a test port in the URL, a
free instance, no boot-time targets and ``--duration 2``. The recording must hold every entity
of the scene and plots at the logging rate.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from quadsitl.log.readers import rrd_entities
from quadsitl.log.rerun_layout import ENTITIES

DURATION_S = 2.0


def _free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_up_rerun_streams_the_scene_and_plots_to_a_viewer(tmp_path: Path) -> None:
    # the binary itself, not the ``rerun`` console script: that wrapper runs the binary as its
    # child and SIGKILLs it on Ctrl-C (the file then lacks its footer), or leaves it running
    # when the wrapper is killed
    import rerun_cli

    rerun = Path(rerun_cli.__file__).with_name("rerun")
    assert rerun.exists(), f"no rerun binary at {rerun} (rerun-sdk installs it)"
    port = _free_tcp_port()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    saved = tmp_path / "live.rrd"
    log = tmp_path / "sink.log"
    with open(log, "w") as f:
        sink = subprocess.Popen([str(rerun), "--serve-grpc", "--bind", "127.0.0.1", "--port", str(port),
                                 "--save", str(saved)], stdout=f, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)
    try:
        end = time.monotonic() + 30
        while "Listening for gRPC" not in log.read_text() and time.monotonic() < end and sink.poll() is None:
            time.sleep(0.1)
        assert "Listening for gRPC" in log.read_text(), log.read_text()
        up = subprocess.run([sys.executable, "-m", "quadsitl", "up", "--rerun", f"rerun+http://127.0.0.1:{port}/proxy",
                             "--instance", "76", "--no-boot-targets", "--duration", str(DURATION_S)],
                            capture_output=True, text=True, timeout=120, env=env, check=False)
        assert up.returncode == 0, up.stdout + up.stderr
        assert "stopped at t=2.0 s simulated" in up.stdout + up.stderr
    finally:
        os.killpg(sink.pid, signal.SIGINT)  # its Ctrl-C: the file is complete when it exits
        try:
            sink.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(sink.pid, signal.SIGKILL)
            sink.wait(5)
    ents = rrd_entities(saved)
    missing = [e for e in ENTITIES if e not in ents]
    assert not missing, (missing, sorted(ents))
    rows = round(DURATION_S * 50)  # the daemon records at 50 Hz of simulated time
    for e in ("/world/vehicle", "/world/vehicle/thrust", "/plots/position/north", "/plots/thrust/rotors"):
        assert ents[e]["rows"] == rows and "sim_time" in ents[e]["timelines"], (e, ents[e])
    assert ents["/world/vehicle/airframe/rotors"]["static_rows"] == 1  # the static scene came too
