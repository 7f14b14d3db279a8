"""The .tlog writer: MAVProxy's format, read back by pymavlink's own reader."""

from __future__ import annotations

import struct

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from quadsitl.log.tlog import TlogError, TlogWriter, iter_records, read_tlog, split_frames


def _messages() -> list:
    return [
        mavlink2.MAVLink_heartbeat_message(2, 12, 129, 0, 4, 3),
        mavlink2.MAVLink_statustext_message(4, b"TFL: path engaged", 0, 0),
        mavlink2.MAVLink_local_position_ned_message(1234, 1.5, -2.0, -3.0, 0.1, 0.2, 0.0),
        mavlink2.MAVLink_attitude_message(1234, 0.01, -0.02, 1.5, 0.0, 0.0, 0.1),
        mavlink2.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
    ]


def _pack(msgs: list, sysid: int = 1) -> list[bytes]:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    return [bytes(m.pack(mav)) for m in msgs]


def test_every_message_written_is_read_back_by_pymavlink(tmp_path):
    # Given 100 rounds of five message types, in and out (two system ids), written as the
    # link endpoint would, with the writer thread flushing in the background
    path = tmp_path / "flight.tlog"
    sent = []
    with TlogWriter(path, flush_interval_s=0.01) as w:
        for _ in range(100):
            for sysid in (1, 255):
                for frame in _pack(_messages(), sysid):
                    w.write(frame, t_us=1_700_000_000_000_000 + 1000 * len(sent))
                    sent.append(frame)
    # When pymavlink's own tlog reader reads the file
    conn = mavutil.mavlink_connection(str(path))
    got = []
    while (m := conn.recv_match()) is not None:
        got.append((m._timestamp, bytes(m.get_msgbuf())))
    conn.close()
    # Then every message is there, in order, with its timestamp
    assert [g[1] for g in got] == sent
    assert got[0][0] == pytest.approx(1_700_000_000.0)
    assert got[-1][0] == pytest.approx(1_700_000_000.0 + 1e-3 * (len(sent) - 1))


def test_record_layout_is_big_endian_microseconds_then_the_frame(tmp_path):
    frame = _pack(_messages()[:1])[0]
    path = tmp_path / "one.tlog"
    with TlogWriter(path, thread=False) as w:
        w.write(frame, t_us=0x0102030405060708)
    data = path.read_bytes()
    assert data[:8] == bytes([1, 2, 3, 4, 5, 6, 7, 8])
    assert data[8:] == frame


def test_datagram_with_several_frames_logs_one_record_per_frame(tmp_path):
    frames = _pack(_messages())
    # MAVLink 1 frame too, and junk between frames that a parser would skip
    mav1 = mavlink2.MAVLink(None)
    mav1.WIRE_PROTOCOL_VERSION = "1.0"
    v1 = bytes(mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(mav1, force_mavlink1=True))
    datagram = frames[0] + b"\x00\x11" + v1 + b"".join(frames[1:]) + frames[0][:5]
    assert split_frames(datagram) == [frames[0], v1, *frames[1:]]
    path = tmp_path / "d.tlog"
    with TlogWriter(path, thread=False) as w:
        assert w.write_datagram(datagram, t_us=5) == len(frames) + 1
    decoded = [m.get_type() for _, m in read_tlog(path)]
    assert decoded == ["HEARTBEAT", "HEARTBEAT", "STATUSTEXT", "LOCAL_POSITION_NED", "ATTITUDE", "COMMAND_LONG"]


def test_a_frame_a_parser_would_refuse_is_not_logged():
    # a corrupted payload byte: the checksum no longer matches, so no peer would parse it
    frames = _pack(_messages())
    bad = bytearray(frames[1])
    bad[12] ^= 0xFF
    assert split_frames(frames[0] + bytes(bad) + frames[2]) == [frames[0], frames[2]]


def test_writer_stamps_with_its_clock_and_counts(tmp_path):
    ticks = iter(range(10, 1000, 10))
    path = tmp_path / "c.tlog"
    with TlogWriter(path, thread=False, clock_us=lambda: next(ticks)) as w:
        for f in _pack(_messages()):
            w.write(f)
        assert w.messages == 5
    assert [r.t_us for r in iter_records(path)] == [10, 20, 30, 40, 50]


def test_truncated_file_is_a_clear_error(tmp_path):
    path = tmp_path / "t.tlog"
    frame = _pack(_messages()[:1])[0]
    path.write_bytes(struct.pack(">Q", 1) + frame + struct.pack(">Q", 2) + frame[:4])
    with pytest.raises(TlogError, match="truncated"):
        list(iter_records(path))


def test_mavlogdump_reads_every_message(tmp_path):
    # The command-line tool people use on tlogs (pymavlink's mavlogdump.py)
    import subprocess
    import sys
    from pathlib import Path

    tool = Path(sys.executable).parent / "mavlogdump.py"
    assert tool.is_file(), "mavlogdump.py (pymavlink) is not installed beside this interpreter"
    path = tmp_path / "d.tlog"
    frames = _pack(_messages()) * 3
    with TlogWriter(path, thread=False) as w:
        for f in frames:
            w.write(f)
    out = subprocess.run(
        [sys.executable, str(tool), str(path)],
        capture_output=True, text=True, timeout=60, check=True,
    ).stdout.splitlines()
    import re

    kinds = [m.group(1) for line in out if (m := re.search(r": ([A-Z_0-9]+) \{", line))]
    assert kinds == ["HEARTBEAT", "STATUSTEXT", "LOCAL_POSITION_NED", "ATTITUDE", "COMMAND_LONG"] * 3
