"""The UM6/UM7/GP9 binary protocol: packets out of captured bytes.

``decode(data)`` returns the :class:`Packet` objects in a capture (bytes as they came from the
serial port: garbage, truncated or corrupted packets are skipped and counted in
:attr:`Capture.stats`). A packet is ``'s' 'n' 'p' PT ADDR D0..D(N-1) CK_HI CK_LO``; the data are
big-endian 32-bit registers (UM7 datasheet rev. 1.6).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Iterator, List, Tuple, Union

from . import _orient

__all__ = ["Capture", "Packet", "decode"]


@dataclass(frozen=True)
class Packet:
    """One packet: its address, packet-type byte and bits, data, and registers
    ``(address, value)`` as 32-bit unsigned words."""

    address: int
    packet_type: int
    has_data: bool
    is_batch: bool
    hidden: bool
    command_failed: bool
    data: bytes
    registers: List[Tuple[int, int]]

    def floats(self) -> List[float]:
        """The data words read as IEEE-754 floats (the UM7's processed and Euler registers)."""
        import struct

        return [struct.unpack(">f", struct.pack(">I", v))[0] for _, v in self.registers]


@dataclass
class Capture:
    """The packets of a capture and the decoder's counters (bytes_in, packets,
    bytes_skipped, checksum_failures, malformed_headers)."""

    packets: List[Packet]
    stats: Dict[str, int] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.packets)

    def __iter__(self) -> Iterator[Packet]:
        return iter(self.packets)

    def __getitem__(self, i: int) -> Packet:
        return self.packets[i]


def decode(data: Union[bytes, bytearray, memoryview]) -> Capture:
    """Decodes every complete packet in ``data`` (bytes of a UM6/UM7/GP9 capture)."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"decode takes bytes, not {type(data).__name__}")
    packets, stats = _orient.decode_packets(bytes(data))
    return Capture([Packet(**p) for p in packets], stats)
