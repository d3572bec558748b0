"""The contact modes of the hybrid shaft–pad system and their integer codes.

The codes are the CF ``flag_values`` of the ``mode`` variable in every output:
0 ``separated`` (p = 0, no friction), 1 ``stick`` (w = 0, friction a reaction),
2 ``slip_forward`` (w > 0), 3 ``slip_backward`` (w < 0); w = φ̇1 − φ̇2.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Mode", "FLAG_MEANINGS", "FLAG_VALUES", "slip_mode", "slip_sign"]


class Mode(IntEnum):
    """Contact mode; the value is the code stored in the ``mode`` variable."""

    SEPARATED = 0
    STICK = 1
    SLIP_FORWARD = 2
    SLIP_BACKWARD = 3

    @property
    def label(self) -> str:
        return self.name.lower()

    @property
    def in_contact(self) -> bool:
        return self is not Mode.SEPARATED


FLAG_VALUES = [int(m) for m in Mode]
FLAG_MEANINGS = " ".join(m.label for m in Mode)


#: built once: the root functions ask for the slip direction at every solver step
_SLIP_SIGNS = {Mode.SLIP_FORWARD: 1, Mode.SLIP_BACKWARD: -1}


def slip_sign(mode: Mode) -> int:
    """+1 in forward slip, −1 in backward slip, 0 otherwise."""
    return _SLIP_SIGNS.get(mode, 0)


def slip_mode(sign: float) -> Mode:
    """The slip mode of direction ``sign`` (> 0 forward, < 0 backward)."""
    if sign > 0:
        return Mode.SLIP_FORWARD
    if sign < 0:
        return Mode.SLIP_BACKWARD
    raise ValueError("slip direction must be non-zero")
