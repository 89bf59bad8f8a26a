"""The serial-bridge firmware's portable C, compiled for this machine, against the codec.

The only check that the firmware and the Python codec agree, byte for byte.
"""

from __future__ import annotations

import random
import shutil
import subprocess
from pathlib import Path

import pytest

from prctl.boards.serial.protocol import (
    MAX_PAYLOAD,
    SYNC,
    CrcFailure,
    DeviceSession,
    ErrorReply,
    ExchangeReply,
    ExchangeRequest,
    Frame,
    FrameDecoder,
    HelloRequest,
    MsgType,
    Status,
    ZeroRequest,
    crc16,
    decode_reply,
    encode_frame,
    encode_reply,
    encode_request,
)
from tests.protocol.serial_examples import (
    EXAMPLES,
    FIRMWARE,
    HELLO,
    PACED,
    drop_byte,
    ex,
    flip_bit,
    only_frame,
)
from tests.protocol.simavr_board import make

#: the firmware's host build
pytestmark = pytest.mark.slow

# ---------------------------------------------------------------------------------
# The firmware, compiled for this machine


@pytest.fixture(scope="module")
def host_test(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`make host-test`: builds protocol.c and device.c with cc and runs the self-test.

    Fails rather than skips without a compiler: this is the only check that the
    firmware and the codec agree.
    """
    for tool in ("make", "cc"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} is not installed; it is needed to check the firmware")
    out = tmp_path_factory.mktemp("host-test")
    assert "selftest: ok" in make(FIRMWARE, "host-test", f"HOST_BUILD={out}")
    return out / "host_test"


def run_host(binary: Path, mode: str, lines: list[str] | None = None) -> list[str]:
    run = subprocess.run(
        [str(binary), mode],
        input="".join(f"{line}\n" for line in lines or []),
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    return run.stdout.splitlines()


def hexs(data: bytes) -> str:
    return data.hex(" ").upper()


def test_firmware_transcript_matches_the_document(host_test: Path) -> None:
    lines = run_host(host_test, "transcript")
    frames = dict(line.split(" ", 1) for line in lines if not line.startswith(("dac ", "hidden")))
    documented = {k: v for k, v in EXAMPLES.items() if k != "resync-stream" and k not in PACED}
    assert {k: v for k, v in frames.items() if k in documented} == documented
    dacs = [tuple(int(x) for x in line.split()[1:]) for line in lines if line.startswith("dac ")]
    assert dacs == [
        (0, 2048, 2048),  # reset: 0 V before anything else
        (1234, 2048, 3071),
        (1244, 2048, 2048),  # ZERO
        (1300, 3071, 1024),
        (1351, 2048, 2048),  # watchdog: more than 50 ms after 1300, not at 1350
        (1400, 3071, 1024),
        (1430, 4095, 0),  # clamped
        (1443, 2048, 2048),  # the EXCHANGE found after the inter-byte timeout
    ]


def test_firmware_clamps_and_recovers_hidden_frames(host_test: Path) -> None:
    lines = dict(line.split(" ", 1) for line in run_host(host_test, "transcript"))
    clamp = decode_reply(only_frame(bytes.fromhex(lines["exchange-clamp-reply"])))
    assert isinstance(clamp, ExchangeReply)
    assert clamp.status == Status.OUTPUT_CLAMPED
    assert lines["hidden-immediate"].strip() == ""
    ms, reply_hex = lines["hidden-reply"].split(" ", 1)
    assert ms == "1443"  # more than 2 ms of silence after 1440
    hidden = decode_reply(only_frame(bytes.fromhex(reply_hex)))
    assert isinstance(hidden, ExchangeReply)
    assert hidden.status == Status.RX_DISCARDED
    assert hidden.ai_codes == (1023, 652, 0, 433)


def test_firmware_crc_matches(host_test: Path) -> None:
    rng = random.Random(20240601)
    data = [b"", b"123456789"] + [rng.randbytes(rng.randrange(1, 80)) for _ in range(200)]
    got = run_host(host_test, "crc", [d.hex() for d in data])
    assert got[1] == "29B1"
    assert got == [f"{crc16(d):04X}" for d in data]


def test_firmware_encoding_matches(host_test: Path) -> None:
    rng = random.Random(7)
    cases = [
        (rng.randrange(256), rng.randrange(256), rng.randbytes(rng.randrange(MAX_PAYLOAD + 1)))
        for _ in range(200)
    ]
    got = run_host(host_test, "encode", [f"{s:02x} {t:02x} {p.hex()}" for s, t, p in cases])
    assert got == [hexs(encode_frame(s, t, p)) for s, t, p in cases]
    assert run_host(host_test, "encode", [f"00 01 {bytes(MAX_PAYLOAD + 1).hex()}"]) == ["too-long"]


def random_stream(rng: random.Random) -> bytes:
    parts: list[bytes] = []
    for _ in range(rng.randrange(8)):
        frame = encode_frame(
            rng.randrange(256), rng.randrange(256), rng.randbytes(rng.randrange(12))
        )
        kind = rng.randrange(6)
        if kind == 0:
            parts.append(frame)
        elif kind == 1:
            parts.append(flip_bit(frame, rng.randrange(100), rng.randrange(8)))
        elif kind == 2:
            parts.append(drop_byte(frame, rng.randrange(100)))
        elif kind == 3:
            parts.append(SYNC + bytes((rng.randrange(256),)))
        elif kind == 4:
            parts.append(bytes(rng.choice([0xA5, 0x5A, 0x00]) for _ in range(rng.randrange(5))))
        else:
            parts.append(rng.randbytes(rng.randrange(10)))
    return b"".join(parts)


def python_decode_line(stream: bytes) -> str:
    decoder = FrameDecoder()
    events: list[Frame | CrcFailure] = []
    for k in range(len(stream)):
        events += decoder.feed_events(stream[k : k + 1])
    events += decoder.flush_events()
    tokens = [
        f"F:{e.seq:02X}:{e.msg_type:02X}:{e.payload.hex().upper()}"
        if isinstance(e, Frame)
        else f"C:{e.seq:02X}:{e.msg_type:02X}"
        for e in events
    ]
    s = decoder.stats
    tokens.append(f"S:{s.frames}:{s.discarded_bytes}:{s.bad_crc}:{s.bad_length}")
    return " ".join(tokens)


def test_firmware_decoder_matches(host_test: Path) -> None:
    rng = random.Random(99)
    streams = [ex("resync-stream"), b"\xa5\x5a\x3c" + HELLO, b"\xa5"]
    streams += [random_stream(rng) for _ in range(400)]
    got = run_host(host_test, "decode", [s.hex() for s in streams])
    assert got[0] == "F:00:01: S:1:5:0:1"
    assert got == [python_decode_line(s) for s in streams]


def random_request(rng: random.Random, seq: int) -> bytes:
    kind = rng.randrange(10)
    if kind == 0:
        return encode_request(seq, HelloRequest())
    if kind == 1:
        return encode_frame(seq, MsgType.HELLO, rng.randbytes(rng.randrange(1, 3)))
    if kind in (2, 3):
        return encode_request(seq, ExchangeRequest((rng.randrange(65536), rng.randrange(65536))))
    if kind == 4:
        return encode_frame(
            seq, MsgType.EXCHANGE, rng.randbytes(rng.choice([0, 1, 2, 3, 5, 6, 20]))
        )
    if kind == 5:
        return encode_frame(seq, MsgType.ZERO, rng.randbytes(rng.choice([0, 0, 1])))
    if kind == 6:
        value = rng.choice([0, 1, 50, 1000, 1001, 65535, rng.randrange(65536)])
        return encode_frame(seq, MsgType.SET_WATCHDOG, value.to_bytes(2, "little"))
    if kind == 7:
        return encode_frame(seq, MsgType.SET_WATCHDOG, rng.randbytes(rng.choice([1, 3])))
    if kind == 8:
        return encode_frame(seq, rng.choice([0x00, 0x05, 0x7F, 0x81, 0x82, 0xFF]), b"")
    frame = encode_request(seq, ZeroRequest())
    return flip_bit(frame, rng.randrange(100), rng.randrange(8))


def test_firmware_device_agrees_with_device_session(host_test: Path) -> None:
    rng = random.Random(4242)
    chunks: list[bytes] = []
    for seq in range(300):
        chunk = random_request(rng, seq % 256)
        if rng.random() < 0.2:
            chunk = rng.randbytes(rng.randrange(4)) + chunk
        chunks.append(chunk)
    # One chunk a millisecond keeps the device's inter-byte timeout out of it until
    # the final quiet 10 ms, which DeviceSession.stall stands for.
    lines = [f"{t + 1} {c.hex()}" for t, c in enumerate(chunks)]
    lines.append(f"{len(chunks) + 10} ")
    got = run_host(host_test, "device", lines)
    assert len(got) == len(lines)

    device = DeviceSession()
    expected = [device.feed(c) for c in chunks] + [device.stall()]
    for out, want in zip(got, expected, strict=True):
        sent = [] if out == "-" else FrameDecoder().feed(bytes.fromhex(out))
        assert len(sent) == len(want), (out, want)
        for frame, item in zip(sent, want, strict=True):
            assert frame.seq == item.seq
            if isinstance(item.message, ErrorReply):
                assert frame.encode() == encode_reply(item.seq, item.message)
            else:
                assert frame.msg_type == item.message.TYPE | 0x80
                decode_reply(frame)
    assert sum(1 for items in expected for i in items if not i.accepted) > 50
