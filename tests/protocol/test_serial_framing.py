"""The serial-bridge framing layer: CRC, the resynchronising decoder, stream properties.

Expected bytes are literals worked out by hand from PROTOCOL.md (and checked against an
independent bitwise CRC), never computed by the code under test.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from prctl.boards.serial.protocol import (
    MAX_PAYLOAD,
    SYNC,
    CrcFailure,
    ErrorCode,
    Frame,
    FrameDecoder,
    crc16,
    encode_frame,
)
from prctl.errors import BoardError
from tests.protocol.serial_examples import (
    EXAMPLES,
    EXCHANGE,
    HELLO,
    drop_byte,
    flip_bit,
    ref_crc,
    ref_frame,
)

# ---------------------------------------------------------------------------------
# CRC


def test_crc_known_answer() -> None:
    assert crc16(b"123456789") == 0x29B1
    assert ref_crc(b"123456789") == 0x29B1


@given(st.binary(max_size=300))
def test_crc_matches_bitwise_reference(data: bytes) -> None:
    assert crc16(data) == ref_crc(data)


def test_example_crcs_are_the_reference_crc() -> None:
    for name, text in EXAMPLES.items():
        if name == "resync-stream":
            continue
        frame = bytes.fromhex(text)
        assert ref_crc(frame[2:-2]) == int.from_bytes(frame[-2:], "big"), name


# ---------------------------------------------------------------------------------
# The decoder on damaged streams


def test_corrupted_crc_is_dropped_and_counted() -> None:
    bad = bytearray(EXCHANGE)
    bad[6] ^= 0x10
    decoder = FrameDecoder()
    events = decoder.feed_events(bytes(bad) + HELLO)
    assert events == [CrcFailure(1, 2), Frame(0, 1, b"")]
    stats = decoder.stats
    assert (stats.frames, stats.bad_crc, stats.discarded_bytes) == (1, 1, len(bad))


def test_corrupted_crc_byte() -> None:
    bad = EXCHANGE[:-1] + bytes((EXCHANGE[-1] ^ 0x01,))
    decoder = FrameDecoder()
    assert decoder.feed(bad) == []
    assert decoder.stats.bad_crc == 1


def test_dropped_byte_loses_only_that_frame() -> None:
    damaged = EXCHANGE[:5] + EXCHANGE[6:]
    decoder = FrameDecoder()
    # The damaged frame borrows the next frame's first byte to make up its length,
    # fails its CRC, and the rescan finds the HELLO intact.
    assert decoder.feed(damaged + HELLO) == [Frame(0, 1, b"")]
    assert decoder.stats.bad_crc == 1
    assert decoder.stats.discarded_bytes == len(damaged)


def test_garbage_before_a_frame() -> None:
    garbage = bytes([0x00, 0xFF, 0x5A, 0xA5, 0x13, 0xA5])
    decoder = FrameDecoder()
    assert decoder.feed(garbage + EXCHANGE) == [Frame(1, 2, bytes.fromhex("0008FF0B"))]
    assert decoder.stats.discarded_bytes == len(garbage)


def test_frame_split_across_many_feeds() -> None:
    decoder = FrameDecoder()
    stream = b"\x42" + EXCHANGE + HELLO
    got: list[Frame] = []
    for k in range(len(stream)):
        got += decoder.feed(stream[k : k + 1])
        if k < len(EXCHANGE):
            assert got == [], "a frame was delivered before its last byte"
    assert got == [Frame(1, 2, bytes.fromhex("0008FF0B")), Frame(0, 1, b"")]
    assert decoder.pending == 0


def test_oversize_length_is_rejected_without_waiting() -> None:
    decoder = FrameDecoder()
    oversize = b"\xa5\x5a" + bytes((MAX_PAYLOAD + 1,))
    assert decoder.feed(oversize) == []
    # Rejected at once: nothing is held back waiting for 72 bytes.
    assert decoder.pending == 0
    assert decoder.stats.bad_length == 1
    assert decoder.feed(HELLO) == [Frame(0, 1, b"")]


def test_frame_hidden_behind_a_false_sync_is_found_on_stall() -> None:
    decoder = FrameDecoder()
    false_sync = b"\xa5\x5a\x3c"  # promises 60 payload bytes that never come
    assert decoder.feed(false_sync + HELLO) == []
    assert decoder.pending == len(false_sync) + len(HELLO)
    assert decoder.flush() == [Frame(0, 1, b"")]
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == len(false_sync)


def test_frame_hidden_behind_a_false_sync_is_found_when_bytes_continue() -> None:
    decoder = FrameDecoder()
    stream = b"\xa5\x5a\x08" + HELLO + EXCHANGE
    assert decoder.feed(stream) == [Frame(0, 1, b""), Frame(1, 2, bytes.fromhex("0008FF0B"))]


def test_partial_frame_waits_then_stall_discards_it() -> None:
    decoder = FrameDecoder()
    assert decoder.feed(EXCHANGE[:7]) == []
    assert decoder.pending == 7
    assert decoder.flush() == []
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == 7


def test_lone_first_sync_byte_is_held() -> None:
    decoder = FrameDecoder()
    assert decoder.feed(b"\x00\xa5") == []
    assert decoder.pending == 1
    assert decoder.feed(HELLO[1:]) == [Frame(0, 1, b"")]


def test_reset_discards_held_bytes() -> None:
    decoder = FrameDecoder()
    decoder.feed(EXCHANGE[:4])
    decoder.reset()
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == 4
    assert decoder.feed(EXCHANGE[4:]) == []


def test_smaller_payload_bound() -> None:
    decoder = FrameDecoder(max_payload=2)
    assert decoder.feed(EXCHANGE + HELLO) == [Frame(0, 1, b"")]
    assert decoder.stats.bad_length == 1


def test_encode_frame_refuses_out_of_range_fields() -> None:
    with pytest.raises(BoardError):
        encode_frame(256, 1)
    with pytest.raises(BoardError):
        encode_frame(0, -1)
    with pytest.raises(BoardError) as too_long:
        encode_frame(0, 1, bytes(MAX_PAYLOAD + 1))
    assert too_long.value.code == ErrorCode.BAD_LENGTH
    assert len(encode_frame(0, 1, bytes(MAX_PAYLOAD))) == MAX_PAYLOAD + 7


# ---------------------------------------------------------------------------------
# Property tests on streams


def chunked(data: bytes, cuts: list[int]) -> Iterator[bytes]:
    edges = sorted({0, len(data), *(c % (len(data) + 1) for c in cuts)})
    for a, b in itertools.pairwise(edges):
        yield data[a:b]


frames_st = st.builds(
    Frame,
    st.integers(0, 255),
    st.integers(0, 255),
    st.binary(max_size=MAX_PAYLOAD),
)


@given(frames_st, st.lists(st.integers(0, 200), max_size=8))
def test_frame_round_trip(frame: Frame, cuts: list[int]) -> None:
    wire = frame.encode()
    assert wire == ref_frame(frame.seq, frame.msg_type, frame.payload)
    decoder = FrameDecoder()
    got: list[Frame] = []
    for chunk in chunked(wire, cuts):
        got += decoder.feed(chunk)
    assert got == [frame]
    assert decoder.pending == 0
    assert decoder.stats.discarded_bytes == 0


def _sync_heavy_bytes() -> st.SearchStrategy[bytes]:
    """Garbage that keeps the resynchroniser busy: sync bytes, false headers, damage."""
    noise = st.binary(max_size=12)
    syncs = st.lists(st.sampled_from([0xA5, 0x5A, 0x00, 0xFF]), max_size=6).map(bytes)
    false_header = st.builds(
        lambda n, rest: SYNC + bytes((n,)) + rest,
        st.integers(0, 255),
        st.binary(max_size=12),
    )
    damaged = st.builds(
        lambda f, k, bit: flip_bit(f.encode(), k, bit), frames_st, st.integers(0), st.integers(0, 7)
    )
    truncated = st.builds(lambda f, k: drop_byte(f.encode(), k), frames_st, st.integers(0))
    return st.lists(st.one_of(noise, syncs, false_header, damaged, truncated), max_size=4).map(
        b"".join
    )


def _could_start_frame(stream: bytes, p: int) -> bool:
    """Whether an independent check finds a CRC-valid frame starting at p."""
    if stream[p : p + 2] != SYNC or p + 3 > len(stream):
        return False
    n = stream[p + 2]
    end = p + 7 + n
    if n > MAX_PAYLOAD or end > len(stream):
        return False
    return ref_crc(stream[p + 2 : end - 2]) == int.from_bytes(stream[end - 2 : end], "big")


@settings(max_examples=300)
@given(
    st.lists(st.tuples(_sync_heavy_bytes(), frames_st), max_size=6),
    _sync_heavy_bytes(),
    st.lists(st.integers(0, 10_000), max_size=12),
)
def test_garbage_between_frames_never_fakes_or_loses_a_frame(
    pairs: list[tuple[bytes, Frame]], tail: bytes, cuts: list[int]
) -> None:
    stream = b""
    starts: set[int] = set()
    for garbage, frame in pairs:
        stream += garbage
        starts.add(len(stream))
        stream += frame.encode()
    stream += tail
    # A stretch of garbage that is itself a valid frame (by chance, 1 in 65536 a
    # candidate) is a real frame, not a decoder fault: leave such cases out.
    assume(not any(_could_start_frame(stream, p) for p in range(len(stream)) if p not in starts))

    decoder = FrameDecoder()
    got: list[Frame] = []
    for chunk in chunked(stream, cuts):
        got += decoder.feed(chunk)
    got += decoder.flush()
    assert got == [frame for _, frame in pairs]
    assert decoder.pending == 0
    stats = decoder.stats
    assert stats.frames == len(pairs)
    assert stats.discarded_bytes == len(stream) - sum(len(f.encode()) for _, f in pairs)


@given(st.binary(max_size=200), st.lists(st.integers(0, 10_000), max_size=10))
def test_chunking_never_changes_the_result(stream: bytes, cuts: list[int]) -> None:
    whole = FrameDecoder()
    expected = whole.feed_events(stream) + whole.flush_events()
    pieces = FrameDecoder()
    got: list[Frame | CrcFailure] = []
    for chunk in chunked(stream, cuts):
        got += pieces.feed_events(chunk)
    got += pieces.flush_events()
    assert got == expected
    assert pieces.stats == whole.stats
