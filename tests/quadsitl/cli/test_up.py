"""``quadsitl up`` argument handling: bad values are clear errors, not tracebacks."""

from __future__ import annotations

import pytest

from quadsitl.cli import build_parser


def _parse(*argv: str):
    return build_parser().parse_args(["up", *argv])


def test_defaults_and_values():
    a = _parse()
    assert (a.speed, a.instance, a.bind, a.profile) == (1.0, 0, "127.0.0.1", "iris")
    a = _parse("--speed", "max", "--home", "47.1,8.2,500", "--instance", "3", "--gcs-target", "127.0.0.1:15000")
    assert a.speed is None and a.instance == 3
    assert (a.home.lat_deg, a.home.lon_deg, a.home.alt_amsl_m) == (47.1, 8.2, 500.0)
    assert a.gcs_target == [("127.0.0.1", 15000)]


@pytest.mark.parametrize("argv", [
    ("--speed", "0"), ("--speed", "fast"), ("--home", "47,8"), ("--home", "95,8,0"),
    ("--gcs-target", "127.0.0.1:99999"), ("--position-source", "radar"),
])
def test_bad_arguments_exit_with_usage_error(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        _parse(*argv)
    assert exc.value.code == 2
    assert "error" in capsys.readouterr().err


def test_unknown_profile_is_a_clear_error(capsys):
    from quadsitl.cli import main

    assert main(["up", "--profile", "no-such-profile", "--instance", "27", "--no-boot-targets", "--duration", "0.1"]) == 2
    assert "no-such-profile" in capsys.readouterr().err


def test_key_new_is_0600_never_overwrites_and_passphrase_matches_mavproxy(tmp_path, capsys):
    import hashlib

    from quadsitl.cli import main
    from quadsitl.link.signing import load_key

    key = tmp_path / "k.hex"
    assert main(["key", "new", str(key)]) == 0
    assert key.stat().st_mode & 0o777 == 0o600 and len(load_key(key)) == 32
    before = key.read_text()
    assert main(["key", "new", str(key)]) == 1 and key.read_text() == before
    assert "not overwriting" in capsys.readouterr().err
    phrase = tmp_path / "p.hex"
    assert main(["key", "new", str(phrase), "--passphrase", "horse"]) == 0
    assert load_key(phrase) == hashlib.sha256(b"horse").digest()  # MAVProxy's 'signing key horse'


@pytest.mark.parametrize("content, why", [("zz\n", "64 hex"), ("00" * 32, "all-zero"), (None, "does not exist")])
def test_bad_signing_key_is_a_clear_error(tmp_path, capsys, content, why):
    from quadsitl.cli import main

    key = tmp_path / "k.hex"
    if content is not None:
        key.write_text(content)
    assert main(["up", "--signing-key", str(key), "--instance", "27", "--no-boot-targets", "--duration", "0.1"]) == 2
    assert why in capsys.readouterr().err


def test_binding_beyond_loopback_needs_a_key(capsys):
    from quadsitl.cli import main

    assert main(["up", "--bind", "0.0.0.0", "--instance", "27", "--no-boot-targets", "--duration", "0.1"]) == 2
    assert "--signing-key" in capsys.readouterr().err
