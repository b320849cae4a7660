"""MAVLink FTP, not implemented: every request is answered with a NAK at once.

So that clients fall back without waiting: MAVProxy's parameter download then uses
PARAM_REQUEST_LIST instead of waiting 10 s for FTP. Numbers from the MAVLink FTP specification
(https://mavlink.io/en/services/ftp.html), which pymavlink's older dialects do not name.
"""

from __future__ import annotations

from typing import Any

__all__ = ["nak_payload"]

_NAK = 129
_ERR_UNKNOWN_COMMAND = 7
_ERR_FILE_NOT_FOUND = 10
#: The requests answered FileNotFound: OpenFileRO 4, CreateFile 6, OpenFileWO 11,
#: CalcFileCRC32 14 (a parameter download opens a file first).
_FILE_REQUESTS = frozenset({4, 6, 11, 14})
_PAYLOAD_BYTES = 251


def nak_payload(request: Any) -> list[int]:
    """The FILE_TRANSFER_PROTOCOL payload that NAKs ``request``'s payload.

    The NAK's one data byte is the error: FileNotFound for the open/create/CRC requests,
    UnknownCommand otherwise; its sequence number is the request's plus one.
    """
    payload = bytes(request)
    seq = int.from_bytes(payload[0:2], "little")
    session, opcode = payload[2], payload[3]
    out = bytearray(_PAYLOAD_BYTES)
    out[0:2] = ((seq + 1) & 0xFFFF).to_bytes(2, "little")
    out[2] = session
    out[3] = _NAK
    out[4] = 1  # size of the data: one error byte
    out[5] = opcode  # req_opcode
    out[12] = _ERR_FILE_NOT_FOUND if opcode in _FILE_REQUESTS else _ERR_UNKNOWN_COMMAND
    return list(out)
