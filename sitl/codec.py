"""A small typed adapter over pymavlink's MAVLink 2 codec (ArduPilot dialect).

The rest of the SITL never touches pymavlink's module-level state: it builds messages through a
:class:`MavEncoder` (one per vehicle: it owns the sequence numbers and, when signing is on, the
outgoing signature timestamp) and decodes datagrams through a :class:`MavParser` (one per peer,
so that a peer's garbage or a half packet never disturbs another peer's stream).

MAVLink 2 is selected by setting ``MAVLINK20=1`` before the dialect is imported, as pymavlink
reads it at import time.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Any

os.environ["MAVLINK20"] = "1"

from pymavlink.dialects.v20 import ardupilotmega as mavlink2  # noqa: E402

from fgw_service.signing import signing_key_from_text  # noqa: E402

__all__ = [
    "mavlink2",
    "MavEncoder",
    "MavParser",
    "ParseResult",
    "SigningConfig",
    "signing_key_from_text",
    "signing_timestamp_now",
]

#: MAVLink 2 signing epoch: 1 January 2015 00:00:00 UTC, in Unix seconds (MAVLink signing spec,
#: https://mavlink.io/en/guide/message_signing.html: "timestamp in 10 microsecond units since
#: 1st January 2015 GMT").
_SIGNING_EPOCH_UNIX_S = 1420070400

#: Messages ArduPilot accepts unsigned even with signing on (GCS_Signing.cpp,
#: ``accept_unsigned_callback``): RADIO_STATUS from a telemetry radio.
_UNSIGNED_ALLOWED = frozenset({mavlink2.MAVLINK_MSG_ID_RADIO_STATUS})


def signing_timestamp_now() -> int:
    """The current MAVLink 2 signing timestamp (10 us units since 2015-01-01 UTC)."""
    return int((time.time() - _SIGNING_EPOCH_UNIX_S) * 100_000)


@dataclass(frozen=True)
class SigningConfig:
    """MAVLink 2 signing: a 32-byte secret key and the link id this end signs with."""

    key: bytes
    link_id: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.key, bytes | bytearray) or len(self.key) != 32:
            raise ValueError("key must be 32 bytes")
        if not 0 <= int(self.link_id) <= 255:
            raise ValueError(f"link_id must lie in [0, 255], got {self.link_id}")


class _Sink:
    """A file-like object pymavlink's encoder writes packed bytes into."""

    def __init__(self) -> None:
        self.chunks: list[bytes] = []

    def write(self, data: bytes) -> None:
        self.chunks.append(bytes(data))


class MavEncoder:
    """Packs messages as one vehicle (system id ``sysid``, component 1: the autopilot).

    Args:
        sysid: the vehicle's MAVLink system id, 1-255.
        compid: the component id; 1 (MAV_COMP_ID_AUTOPILOT1) is what MAVSDK looks for.
        signing: sign every outgoing packet with this key when given.
    """

    def __init__(self, sysid: int, compid: int = 1, signing: SigningConfig | None = None) -> None:
        if not 1 <= int(sysid) <= 255:
            raise ValueError(f"sysid must lie in [1, 255], got {sysid}")
        self._sink = _Sink()
        self.mav = mavlink2.MAVLink(self._sink, srcSystem=int(sysid), srcComponent=int(compid))
        self.mav.robust_parsing = True
        if signing is not None:
            self.mav.signing.secret_key = bytes(signing.key)
            self.mav.signing.link_id = signing.link_id
            self.mav.signing.sign_outgoing = True
            self.mav.signing.timestamp = signing_timestamp_now()

    def pack(self, msg: Any) -> bytes:
        """The wire bytes of ``msg`` (a pymavlink message built by :meth:`build`)."""
        self.mav.send(msg)
        data = b"".join(self._sink.chunks)
        self._sink.chunks.clear()
        return data

    def build(self, name: str, *args: Any, **kwargs: Any) -> Any:
        """Build a message by its lower-case name, e.g. ``build("heartbeat", ...)``."""
        return getattr(self.mav, f"{name}_encode")(*args, **kwargs)

    def encode(self, name: str, *args: Any, **kwargs: Any) -> bytes:
        """Build and pack in one go."""
        return self.pack(self.build(name, *args, **kwargs))


@dataclass
class ParseResult:
    """What one datagram held: the good messages and a description of what was dropped."""

    messages: list[Any] = field(default_factory=list)
    dropped: list[str] = field(default_factory=list)  # one reason per dropped piece
    dropped_bytes: int = 0


class MavParser:
    """Decodes the datagrams of one peer. Every datagram is parsed on its own.

    A MAVLink packet never spans UDP datagrams, so a half packet left at the end of a datagram is
    dropped (and reported) rather than glued to the next datagram's bytes.

    Args:
        signing: when given, unsigned or wrongly signed packets are rejected (reported as
            dropped with the reason ``Invalid signature``), except RADIO_STATUS as ArduPilot.
    """

    def __init__(self, signing: SigningConfig | None = None) -> None:
        self.mav = _new_parser()
        if signing is not None:
            self.mav.signing.secret_key = bytes(signing.key)
            self.mav.signing.link_id = signing.link_id
            self.mav.signing.timestamp = signing_timestamp_now()
            self.mav.signing.allow_unsigned_callback = _allow_unsigned

    def _reset(self) -> None:
        """Forget a half packet: a fresh parser (pymavlink's public constructor, so no private
        parser field is touched) that keeps this peer's signing state, whose per-stream
        timestamps refuse replayed packets."""
        signing = self.mav.signing
        self.mav = _new_parser()
        self.mav.signing = signing

    def parse(self, datagram: bytes) -> ParseResult:
        """Decode one datagram."""
        out = ParseResult()
        try:
            msgs = self.mav.parse_buffer(datagram) or []
        except Exception as exc:  # pymavlink raises a few non-MAVError types on odd input
            out.dropped.append(f"parser error: {exc}")
            out.dropped_bytes += len(datagram)
            self._reset()
            return out
        for m in msgs:
            if isinstance(m, mavlink2.MAVLink_bad_data):
                out.dropped.append(str(getattr(m, "reason", "bad data")))
                out.dropped_bytes += len(getattr(m, "data", b""))
            elif isinstance(m, mavlink2.MAVLink_unknown):
                msg_id = m.get_type().rpartition("_")[2]  # "UNKNOWN_<id>"
                out.dropped.append(f"unknown message id {msg_id}")
                out.dropped_bytes += len(getattr(m, "data", b""))
            else:
                out.messages.append(m)
        leftover = self.mav.buf_len()
        if leftover > 0:
            out.dropped.append("truncated packet")
            out.dropped_bytes += leftover
            self._reset()
        return out


def _new_parser() -> Any:
    mav = mavlink2.MAVLink(None, srcSystem=0, srcComponent=0)
    mav.robust_parsing = True
    return mav


def _allow_unsigned(_mav: Any, msg_id: int) -> bool:
    return msg_id in _UNSIGNED_ALLOWED
