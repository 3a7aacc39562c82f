#!/usr/bin/python3
"""Plots a .hair file (front and side views) to a PNG: tools/plot_hair.py FILE.hair OUT.png"""
import struct
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def read_hair(path):
    b = open(path, "rb").read()
    assert b[:4] == b"HAIR"
    nh, npts, flags, dseg = struct.unpack_from("<IIII", b, 4)
    off = 128
    if flags & 1:
        segs = np.frombuffer(b, "<u2", nh, off).astype(int)
        off += 2 * nh
    else:
        segs = np.full(nh, dseg)
    pts = np.frombuffer(b, "<f4", 3 * npts, off).reshape(-1, 3)
    starts = np.concatenate([[0], np.cumsum(segs + 1)])
    return [pts[starts[i]:starts[i + 1]] for i in range(nh)]


def main():
    curves = read_hair(sys.argv[1])
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.5))
    views = [(0, 1, "front (x, y)"), (2, 1, "side (z, y)"), (0, 2, "top (x, z)")]
    step = max(1, len(curves) // 2500)
    for ax, (a, b, title) in zip(axes, views):
        for c in curves[::step]:
            ax.plot(c[:, a], c[:, b], lw=0.3, color="saddlebrown", alpha=0.6)
        t = np.linspace(0, 2 * np.pi, 200)
        r = {0: 0.078, 1: 0.090, 2: 0.096}
        ax.plot(r[a] * np.cos(t), r[b] * np.sin(t), "k-", lw=1)
        ax.set_aspect("equal")
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=64)


if __name__ == "__main__":
    main()
