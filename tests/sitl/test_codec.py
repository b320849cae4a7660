"""The codec's parser: a half packet is dropped and forgotten, signing state survives it."""

from __future__ import annotations

from sitl.codec import MavEncoder, MavParser, SigningConfig

KEY = bytes(range(32))


def _heartbeat(enc: MavEncoder) -> bytes:
    return enc.encode("heartbeat", 6, 8, 0, 0, 0, 3)


def test_half_packet_is_dropped_and_the_next_datagram_parses():
    enc = MavEncoder(255)
    parser = MavParser()
    good = _heartbeat(enc)
    half = parser.parse(good + _heartbeat(enc)[:7])  # a whole packet, then a cut one
    assert [m.get_type() for m in half.messages] == ["HEARTBEAT"]
    assert half.dropped == ["truncated packet"] and half.dropped_bytes == 7
    # the cut packet's bytes are not glued to the next datagram's
    again = parser.parse(_heartbeat(enc))
    assert [m.get_type() for m in again.messages] == ["HEARTBEAT"] and not again.dropped
    # garbage with a plausible header asks for more bytes than it has: also forgotten
    junk = parser.parse(bytes([0xFD, 200, 0, 0, 0, 1, 1, 0, 0, 0]) + b"\x01" * 20)
    assert not junk.messages and "truncated packet" in junk.dropped
    assert [m.get_type() for m in parser.parse(_heartbeat(enc)).messages] == ["HEARTBEAT"]


def test_a_reset_keeps_the_peer_s_signing_state():
    signing = SigningConfig(KEY)
    sender = MavEncoder(255, 190, signing)
    parser = MavParser(signing)
    first = _heartbeat(sender)
    assert [m.get_type() for m in parser.parse(first).messages] == ["HEARTBEAT"]
    assert parser.parse(_heartbeat(sender)[:9]).dropped == ["truncated packet"]  # a reset
    # a replay of the first (signed, old timestamp) is still refused after the reset
    replay = parser.parse(first)
    assert not replay.messages and replay.dropped
    assert [m.get_type() for m in parser.parse(_heartbeat(sender)).messages] == ["HEARTBEAT"]
    # and an unsigned packet is still refused
    plain = MavEncoder(254)
    assert not parser.parse(_heartbeat(plain)).messages

