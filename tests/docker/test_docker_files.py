"""The README's Docker commands against docker/Dockerfile and docker/compose.yaml.

No Docker engine runs on this project's machines (developers' and CI's alike: only the client
is installed), so the image itself is not built here. What these tests hold instead: every
file the Dockerfile copies exists and together they are every package pyproject.toml installs
with its package data; the ENTRYPOINT is the project's console script and its CMD, the
compose file's command and the README's ``docker run ... key new`` are real ``quadsitl``
command lines that run (against a temporary directory for ``/state`` and on 127.0.0.1); and
the ports, volume and image tag the README uses are the ones the files declare.
"""

from __future__ import annotations

import hashlib
import json
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import yaml

from quadsitl.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = ROOT / "docker" / "Dockerfile"
COMPOSE = ROOT / "docker" / "compose.yaml"
STATE = "/state"


def _instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of the Dockerfile, continuation lines joined, comments dropped."""
    out: list[tuple[str, str]] = []
    text = re.sub(r"\\\n", " ", DOCKERFILE.read_text())
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            word, _, rest = line.partition(" ")
            out.append((word.upper(), rest.strip()))
    return out


def _one(kind: str) -> str:
    found = [arg for k, arg in _instructions() if k == kind]
    assert len(found) == 1, (kind, found)
    return found[0]


def _readme_docker_lines() -> list[list[str]]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"### Docker\n.*?```sh\n(.*?)```", text, re.S)
    assert block, "the README's Docker section has no sh block"
    return [shlex.split(line, comments=True) for line in block.group(1).splitlines() if line.strip()]


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_copied_file_exists_and_they_hold_every_installed_package() -> None:
    copied: set[str] = set()
    for src_dst in (arg for k, arg in _instructions() if k == "COPY"):
        *sources, _dest = src_dst.split()
        for src in sources:
            assert (ROOT / src).exists(), f"COPY {src}: no such file in the build context"
            copied.add(src.rstrip("/"))
    project = _pyproject()
    assert project["project"]["readme"] in copied and "pyproject.toml" in copied  # pip install . reads both
    for pattern in project["tool"]["setuptools"]["packages"]["find"]["include"]:
        top = pattern.rstrip("*")
        assert top in copied, f"package {pattern} is installed by pyproject.toml but not copied into the image"
        assert (ROOT / top / "__init__.py").exists()
    for package in project["tool"]["setuptools"]["package-data"]:
        assert package in copied, f"{package}'s package data is not copied into the image"
    assert _one("FROM").startswith("python:3.11"), "the image's Python is the one CI tests (3.11)"


def test_the_build_context_leaves_out_the_venv_and_git() -> None:
    ignored = (ROOT / "docker" / "Dockerfile.dockerignore").read_text().split()
    assert {".venv", ".git"} <= set(ignored)


def test_entrypoint_is_the_console_script_and_cmd_is_a_valid_up() -> None:
    assert json.loads(_one("ENTRYPOINT")) == ["quadsitl"]
    assert _pyproject()["project"]["scripts"]["quadsitl"] == "quadsitl.cli:main"
    cmd = json.loads(_one("CMD"))
    args = build_parser().parse_args(cmd)
    assert args.command == "up" and args.bind == "0.0.0.0"
    # beyond loopback only with a key, and the key lives in the state volume
    assert args.signing_key == f"{STATE}/signing.key" and args.state_dir == STATE
    assert json.loads(_one("VOLUME")) == [STATE]
    assert _one("EXPOSE").split() == ["18570/udp", "14580/udp"]  # instance 0's GCS and API links


def _state_swapped(argv: list[str], state: Path) -> list[str]:
    return [a.replace(STATE, str(state)) for a in argv]


def _up(argv: list[str], timeout_s: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "quadsitl", *argv], capture_output=True, text=True,
                          timeout=timeout_s, check=False)


def test_readme_docker_commands_match_the_files_and_run(tmp_path: Path, capsys) -> None:
    build, key_new, run, compose = _readme_docker_lines()
    # docker build -f docker/Dockerfile -t quadsitl .
    assert build[:2] == ["docker", "build"] and build[-1] == "."
    assert (ROOT / build[build.index("-f") + 1]).resolve() == DOCKERFILE
    tag = build[build.index("-t") + 1]
    ports = sorted(_one("EXPOSE").split())
    for line in (key_new, run):
        assert line[:3] == ["docker", "run", "--rm"]
        volume = line[line.index("-v") + 1]
        assert volume.split(":")[1] == STATE  # the named volume is mounted where the image keeps its state
    assert sorted(p.split(":", 1)[1] for p in run[3:] if ":" in p and p.endswith("/udp")) == ports
    assert sorted(run[i + 1].split(":")[0] + "/udp" for i, a in enumerate(run) if a == "-p") == ports
    assert run[-1] == tag  # no arguments: the image's CMD
    # docker run ... quadsitl key new /state/signing.key --passphrase WORD: the ENTRYPOINT + these arguments
    assert key_new[key_new.index(tag) - 1] != "-t" and key_new[key_new.index(tag) + 1] == "key"
    state = tmp_path / "state"
    state.mkdir()
    key_args = _state_swapped(key_new[key_new.index(tag) + 1:], state)
    # without the key the image's CMD refuses to start (0.0.0.0 needs one): exit 2, naming the file
    cmd = _state_swapped(json.loads(_one("CMD")), state)
    cmd_here = [a if a != "0.0.0.0" else "127.0.0.1" for a in cmd]  # tests bind loopback only
    missing = _up(cmd_here + ["--instance", "75", "--no-boot-targets", "--duration", "1"])
    assert missing.returncode == 2 and "signing.key" in missing.stderr, missing.stderr
    assert main(key_args) == 0
    key_file = state / "signing.key"
    assert key_file.read_text().strip() == hashlib.sha256(b"WORD").hexdigest()  # MAVProxy's `signing key WORD`
    assert key_file.stat().st_mode & 0o777 == 0o600
    capsys.readouterr()
    # then the CMD runs: the key loads from the volume, the state directory is written
    up = _up(cmd_here + ["--instance", "75", "--no-boot-targets", "--duration", "1"])
    assert up.returncode == 0, up.stdout + up.stderr
    out = up.stdout + up.stderr
    assert "ready" in out and re.search(r"stopped at t=1\.0 s simulated", out), out
    assert any(p.name != "signing.key" for p in state.iterdir()), sorted(state.iterdir())
    # docker compose -f docker/compose.yaml up --build
    assert compose[:3] == ["docker", "compose", "-f"] and (ROOT / compose[3]).resolve() == COMPOSE
    assert compose[4:6] == ["up", "--build"]


def test_compose_builds_this_dockerfile_and_runs_a_valid_up() -> None:
    doc = yaml.safe_load(COMPOSE.read_text())
    svc = doc["services"]["quadsitl"]
    context = (COMPOSE.parent / svc["build"]["context"]).resolve()
    assert context == ROOT and (context / svc["build"]["dockerfile"]).resolve() == DOCKERFILE
    # host.docker.internal resolves inside the container only (extra_hosts maps it to the host):
    # here the targets are parsed with loopback in its place, as `up` resolves them at start
    host = "host.docker.internal"
    assert "--gcs-target=host.docker.internal:14550" in svc["command"]
    assert "--api-target=host.docker.internal:14540" in svc["command"]
    assert f"{host}:host-gateway" in svc["extra_hosts"]
    args = build_parser().parse_args([a.replace(host, "127.0.0.1") for a in svc["command"]])
    assert args.command == "up" and args.bind == "0.0.0.0" and args.state_dir == STATE
    assert args.signing_key == f"{STATE}/signing.key"
    assert args.gcs_target == [("127.0.0.1", 14550)] and args.api_target == [("127.0.0.1", 14540)]
    assert sorted(svc["ports"]) == sorted(f"{p.split('/')[0]}:{p}" for p in _one("EXPOSE").split())
    volume, mount = svc["volumes"][0].split(":")
    assert mount == STATE and volume in doc["volumes"]
    assert svc["stop_signal"] == "SIGTERM"  # the daemon's clean stop (state flushed, summary printed)

