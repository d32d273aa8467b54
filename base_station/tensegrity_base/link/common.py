"""Names shared by the link's modules: node ids, errors, what a HELLO told us, log helpers."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

BASE_NODE = 0
ALL_STRUTS = 15


class LinkError(RuntimeError):
    """The link failed: a strut is missing, refused, or did not answer. The message names it;
    `struts` (when set) lists the struts that did not answer."""

    struts: list[int]


class CommandRejected(LinkError):
    """A strut answered a command with NACK; `strut`, `code` (nack_codes name) and `detail`."""

    def __init__(self, strut: int, command: str, code: str, detail: int):
        super().__init__(f"strut {strut} refused {command}: {code} (detail {detail})")
        self.strut, self.command, self.code, self.detail = strut, command, code, detail


def node_of(strut: int) -> int:
    return strut + 1


def strut_of(node: int) -> int:
    return node - 1


@dataclass
class StrutInfo:
    """A discovered strut (from its HELLO)."""

    strut: int
    addr: tuple[str, int]
    fw: str
    proto_version: int
    table_hash: int
    boot_id: int
    capabilities: int


def _refusal_text(strut: int, addr: tuple[str, int], code: str) -> str:
    why = {"TABLE_MISMATCH": "its table tag differs from ours: firmware built from another messages.json",
           "BAD_MAC": "its frames fail authentication: its key differs from ours (or the tables differ)",
           "BAD_VERSION": "it speaks another protocol version"}[code]
    return f"strut {strut} at {addr[0]}:{addr[1]} refused: {why} ({code})"


def _loggable(message: dict[str, Any]) -> dict[str, Any]:
    return {k: (v.hex() if isinstance(v, bytes | bytearray) else v) for k, v in message.items()}
