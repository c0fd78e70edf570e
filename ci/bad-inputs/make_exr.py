#!/usr/bin/env python3
"""Writes the hand-made EXRs of the bad-input corpus (uncompressed scanline OpenEXR, written
byte by byte so that each says exactly what it should): all-nan.exr and all-inf.exr (8x8 half
RGB, every value NaN or +Inf), absurd-dimensions.exr (a 2^30 x 2^30 header with two chunks)
and too-large.exr (a 40000 x 40000 header with its offset table and no pixels)."""
import struct


def attr(name, typ, data):
    return name.encode() + b"\0" + typ.encode() + b"\0" + struct.pack("<i", len(data)) + data


def header(w, h):
    channels = b"".join(c.encode() + b"\0" + struct.pack("<iB3xii", 1, 0, 1, 1) for c in "BGR") + b"\0"
    window = struct.pack("<iiii", 0, 0, w - 1, h - 1)
    out = b"\x76\x2f\x31\x01" + struct.pack("<i", 2)
    out += attr("channels", "chlist", channels) + attr("compression", "compression", b"\0")
    out += attr("dataWindow", "box2i", window) + attr("displayWindow", "box2i", window)
    out += attr("lineOrder", "lineOrder", b"\0") + attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
    out += attr("screenWindowCenter", "v2f", struct.pack("<ff", 0, 0)) + attr("screenWindowWidth", "float", struct.pack("<f", 1.0))
    return out + b"\0"


def filled(w, h, half_bits):
    hdr = header(w, h)
    line = struct.pack("<H", half_bits) * w * 3
    chunk = lambda y: struct.pack("<ii", y, len(line)) + line
    first = len(hdr) + 8 * h
    offsets = b"".join(struct.pack("<Q", first + y * len(chunk(y))) for y in range(h))
    return hdr + offsets + b"".join(chunk(y) for y in range(h))


def claims(w, h, rows):
    hdr = header(w, h)
    at = len(hdr) + 8 * rows
    return hdr + struct.pack("<Q", at) * rows + struct.pack("<ii", 0, 6) + b"\0" * 6


files = {
    "all-nan.exr": filled(8, 8, 0x7E00),
    "all-inf.exr": filled(8, 8, 0x7C00),
    "absurd-dimensions.exr": claims(1 << 30, 1 << 30, 2),
    "too-large.exr": claims(40000, 40000, 40000),
}
if __name__ == "__main__":
    for name, data in files.items():
        with open(name, "wb") as f:
            f.write(data)
