#!/usr/bin/python3
"""Writes a long EVT 2.0 file by repeating a recorded one end to end in time (each copy's
TIME_HIGH words shifted past the previous copy), for reader benchmarks: `evtraj info` against
expelliarmus on tens of millions of events (bench/evt2_info_side_by_side.sh).

usage: make_long_evt2.py IN.raw OUT.raw MIN_EVENTS
"""
import os
import sys

import numpy as np


def main():
    src, dst, want = sys.argv[1], sys.argv[2], int(sys.argv[3])
    data = open(src, "rb").read()
    # the '%' header lines, kept as they are
    pos = 0
    while data.startswith(b"%", pos):
        end = data.index(b"\n", pos) + 1
        pos = end
        if data[pos - 6:pos] == b"% end\n":
            break
    header, words = data[:pos], np.frombuffer(data[pos:], dtype="<u4")
    kind = words >> 28
    cd = int(np.count_nonzero((kind == 0) | (kind == 1)))
    th = kind == 8
    first_th, last_th = int((words[th] & 0x0FFFFFFF).min()), int((words[th] & 0x0FFFFFFF).max())
    step = last_th - first_th + 1
    copies = -(-want // cd)
    if last_th + (copies - 1) * step >= 1 << 28:
        sys.exit("make_long_evt2.py: too many copies for the 28-bit TIME_HIGH")
    with open(dst + ".tmp", "wb") as out:
        out.write(header)
        for k in range(copies):
            w = words.copy()
            w[th] = (8 << 28) | ((w[th] & 0x0FFFFFFF) + k * step)
            out.write(w.tobytes())
    os.replace(dst + ".tmp", dst)
    print(f"{dst}: {copies} copies of {src}, {copies * cd} CD events")


if __name__ == "__main__":
    main()
