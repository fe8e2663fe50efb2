"""Read an X window dump (``xwd -root``) into an RGB array, for screenshots in tests."""

from __future__ import annotations

import struct

import numpy as np


def read_xwd(data: bytes) -> np.ndarray:
    """RGB image ``(H, W, 3)`` uint8 of a TrueColor XWD dump of 24 or 32 bits a pixel."""
    f = struct.unpack(">25I", data[:100])
    header_size, width, height = f[0], f[4], f[5]
    byte_order, bpp, bpl, ncolors = f[7], f[11], f[12], f[19]
    masks = f[14], f[15], f[16]
    if bpp not in (24, 32):
        raise ValueError(f"XWD with {bpp} bits a pixel; expected 24 or 32")
    off = header_size + 12 * ncolors
    nbytes = bpp // 8
    raw = np.frombuffer(data[off : off + bpl * height], dtype=np.uint8).reshape(height, bpl)
    raw = raw[:, : width * nbytes].reshape(height, width, nbytes).astype(np.uint32)
    order = range(nbytes) if byte_order == 0 else range(nbytes - 1, -1, -1)
    px = np.zeros((height, width), dtype=np.uint32)
    for j, i in enumerate(order):
        px |= raw[..., i] << np.uint32(8 * j)

    def channel(mask: int) -> np.ndarray:
        shift = (mask & -mask).bit_length() - 1
        return ((px & np.uint32(mask)) >> np.uint32(shift)).astype(np.uint8)

    return np.dstack([channel(m) for m in masks])
