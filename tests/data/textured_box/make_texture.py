#!/usr/bin/env python3
"""Writes checker.png: a 64x64 RGB 8-bit (sRGB) texture, an 8x8 checker of two colours in
8x8-texel squares, darker towards the top row and redder towards the right column, so that a
flipped or mirrored lookup reads different colours. Run from this folder."""

import struct
import zlib

W = H = 64
A, B = (200, 90, 40), (60, 110, 190)
rows = []
for y in range(H):
    row = bytearray([0])  # filter type 0
    for x in range(W):
        c = A if ((x // 8) + (y // 8)) % 2 == 0 else B
        g = 0.55 + 0.45 * y / (H - 1)
        red = 0.8 + 0.2 * x / (W - 1)
        row += bytes([round(c[0] * g * red), round(c[1] * g), round(c[2] * g)])
    rows.append(bytes(row))


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(b"".join(rows), 9)) + chunk(b"IEND", b"")
with open("checker.png", "wb") as f:
    f.write(png)
