"""The one exception type of the codec."""
from __future__ import annotations


class ProtocolError(ValueError):
    """A frame or a value the codec refuses.

    Attributes:
        code: the `codec_errors` name from messages.json (e.g. ``"BAD_MAC"``, ``"TRUNCATED"``).
        message: plain words naming the field or byte offset at fault.
    """

    def __init__(self, code: str, message: str) -> None:
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message
