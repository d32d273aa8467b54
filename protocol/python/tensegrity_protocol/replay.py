"""The receiver's replay guard (SPEC section 4, decode step 9)."""
from __future__ import annotations

from tensegrity_protocol.errors import ProtocolError


class ReplayGuard:
    """Newest accepted (boot_id, counter) per source node.

    A frame from `src` passes when its boot_id is greater than the one kept, or equal with a
    greater counter; then it becomes the newest. Anything else is REPLAY and changes nothing.
    `reboots` counts, per source, how often a greater boot_id was accepted after the first frame
    (the caller treats that as "the peer restarted": SPEC section 9).
    """

    def __init__(self) -> None:
        self._newest: dict[int, tuple[int, int]] = {}
        self.reboots: dict[int, int] = {}

    def newest(self, src: int) -> tuple[int, int] | None:
        """(boot_id, counter) last accepted from `src`, or None before its first frame."""
        return self._newest.get(src)

    def sources(self) -> list[int]:
        """Source nodes from which a frame has been accepted."""
        return sorted(self._newest)

    def would_accept(self, src: int, boot_id: int, counter: int) -> bool:
        """Whether check_and_update would accept this frame (changes nothing)."""
        last = self._newest.get(src)
        return last is None or (boot_id, counter) > last

    def check_and_update(self, src: int, boot_id: int, counter: int) -> bool:
        """Accept and record the frame or raise ProtocolError REPLAY.

        Returns True when the frame starts a new boot of `src` (its first frame, or a greater
        boot_id than before), False for a newer frame of the same boot.
        """
        last = self._newest.get(src)
        if last is not None and (boot_id, counter) <= last:
            raise ProtocolError("REPLAY", f"node {src}: boot_id {boot_id} counter {counter} is not newer than "
                                          f"the last accepted boot_id {last[0]} counter {last[1]}")
        self._newest[src] = (boot_id, counter)
        new_boot = last is None or boot_id > last[0]
        if last is not None and boot_id > last[0]:
            self.reboots[src] = self.reboots.get(src, 0) + 1
        return new_boot

    def forget(self, src: int) -> None:
        """Drop what is known about `src` (e.g. after a key rotation)."""
        self._newest.pop(src, None)
