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
