#!/usr/bin/env python3
"""Writes the binary seeds of fuzz_can_frame and fuzz_mt_stream (tests/fuzz/*/): the candump
session in candump/session.log as fuzz_can_frame's 12-byte records (fuzz_can_frame.cpp gives the
layout), and MT messages (MTData of the configuration gazestab sets, replies, an Error, noise) in
fuzz_mt_stream's layout (the stream, then FuzzedDataProvider's tail: chunk size, max-payload
flag, output settings, output mode, read from the end). Run from anywhere; rewrites the seeds."""
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent


def can_records(lines, frames_per_cycle=4):
    out = bytearray()
    for n, line in enumerate(lines):
        frame = line.split()[-1]
        ident, data = frame.split("#")
        payload = bytes.fromhex(data.replace(".", ""))
        control = 0x01 if n % frames_per_cycle == frames_per_cycle - 1 else 0x00
        control |= (n % 3) << 4  # 0-2 ms old
        out += bytes([control]) + struct.pack("<HB", int(ident, 16), len(payload))
        out += payload.ljust(8, b"\0")
    return bytes(out)


def mt_frame(mid, data=b""):
    body = bytes([0xFF, mid, len(data)]) + data
    return bytes([0xFA]) + body + bytes([(-sum(body)) & 0xFF])


def mtdata(counter, gyr):
    floats = (0.1, -0.2, 9.81) + gyr + (0.5, 0.01, 0.8)
    return mt_frame(0x32, struct.pack(">9fH", *floats, counter))


def mt_seed(stream, mode=0x0002, settings=0x00000001, chunk=599):
    tail = struct.pack("<H", chunk) + b"\x01" + struct.pack("<I", settings) + struct.pack("<H", mode)
    return stream + tail


def main():
    session = (HERE / "candump" / "session.log").read_text().splitlines()
    (HERE / "can_frame" / "session.bin").write_bytes(can_records(session))
    (HERE / "can_frame" / "one_per_cycle.bin").write_bytes(can_records(session, 1))
    samples = b"".join(mtdata(c, (0.01 * c, -0.02, 0.3)) for c in range(1, 4))
    (HERE / "mt_stream" / "mtdata.bin").write_bytes(mt_seed(samples))
    replies = (mt_frame(0x31) + mt_frame(0xD1) + mt_frame(0xD3) + mt_frame(0x11)
               + mt_frame(0x42, b"\x04") + mt_frame(0x01, struct.pack(">I", 0x00500321)))
    (HERE / "mt_stream" / "config_replies.bin").write_bytes(mt_seed(replies))
    noisy = b"\x00\xFA\xFF\x32\xFF" + samples[:20] + b"\xFA\x13" + samples
    (HERE / "mt_stream" / "resync.bin").write_bytes(mt_seed(noisy, chunk=7))
    fixed = mt_frame(0x32, struct.pack(">9iH", *[int(v * (1 << 20)) for v in
                                                   (0.1, -0.2, 9.81, 0.01, -0.02, 0.3, 0.5, 0.01, 0.8)], 9))
    (HERE / "mt_stream" / "fixed_point.bin").write_bytes(mt_seed(fixed, settings=0x00000101))


if __name__ == "__main__":
    main()
