"""Fault bits as names (protocol/messages.json's fault_bits, through the protocol package)."""
from __future__ import annotations

from functools import lru_cache


@lru_cache(maxsize=1)
def _bits() -> dict[int, str]:
    from tensegrity_protocol.table import default_table

    return {int(e["bit"]): str(e["name"]) for e in default_table().raw["fault_bits"]}


def cause_name(bit: object) -> str:
    """The name of fault bit number `bit` (a FAULT message's cause), e.g. 9 -> LOOP_OVERRUN."""
    try:
        return _bits().get(int(bit), f"bit {bit}")  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(bit)


def flag_names(flags: object) -> list[str]:
    """The names of the bits set in a fault_flags word."""
    try:
        f = int(flags)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return []
    return [name for bit, name in sorted(_bits().items()) if f >> bit & 1]
