"""MAVLink 2 signing keys, shared by the daemon and the SITL so one passphrase signs both ends."""

from __future__ import annotations

import hashlib

__all__ = ["signing_key_from_text"]


def signing_key_from_text(text: str) -> bytes:
    """A 32-byte signing key from a file's or an environment variable's text.

    64 hexadecimal digits are the key itself; anything else is a passphrase hashed with SHA-256,
    which is how MAVProxy's ``signing setup PASSPHRASE`` derives its key (MAVProxy
    ``mavproxy_signing.py``), so the same passphrase works with it too.
    """
    stripped = text.strip()
    if not stripped:
        raise ValueError("signing key text is empty")
    if len(stripped) == 64:
        try:
            return bytes.fromhex(stripped)
        except ValueError:
            pass
    return hashlib.sha256(stripped.encode("utf-8")).digest()
