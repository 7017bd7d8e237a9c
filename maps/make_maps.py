#!/usr/bin/env python3
"""Draws the hand-designed example maps of maps/ (1 px = 1 mm) and their sidecars.

Pure standard library (zlib PNG writer), so it runs anywhere:  python3 maps/make_maps.py
The random paper-like map (paper.png) comes from `crrt gen-map` instead; see maps/README.md.
"""
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


class Grid:
    def __init__(self, w, h):
        self.w, self.h = w, h
        self.px = bytearray([255]) * (w * h)  # 255 free, 0 obstacle

    def block(self, x0, y0, x1, y1):
        """Fill world rectangle [x0, x1) x [y0, y1) (y up, mm)."""
        for y in range(max(0, y0), min(self.h, y1)):
            row = self.h - 1 - y
            for x in range(max(0, x0), min(self.w, x1)):
                self.px[row * self.w + x] = 0

    def disc(self, cx, cy, r):
        for y in range(max(0, cy - r), min(self.h, cy + r + 1)):
            for x in range(max(0, cx - r), min(self.w, cx + r + 1)):
                if (x + 0.5 - cx) ** 2 + (y + 0.5 - cy) ** 2 <= r * r:
                    self.px[(self.h - 1 - y) * self.w + x] = 0

    def rotated(self, cx, cy, hw, hh, deg):
        a = math.radians(deg)
        c, s = math.cos(a), math.sin(a)
        reach = int(math.hypot(hw, hh)) + 1
        for y in range(max(0, cy - reach), min(self.h, cy + reach)):
            for x in range(max(0, cx - reach), min(self.w, cx + reach)):
                dx, dy = x + 0.5 - cx, y + 0.5 - cy
                u, v = dx * c + dy * s, -dx * s + dy * c
                if abs(u) <= hw and abs(v) <= hh:
                    self.px[(self.h - 1 - y) * self.w + x] = 0

    def save(self, name, start, goal, radius, note):
        raw = b"".join(b"\x00" + bytes(self.px[r * self.w:(r + 1) * self.w]) for r in range(self.h))

        def chunk(t, d):
            return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

        png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", self.w, self.h, 8, 0, 0, 0, 0))
               + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
        with open(os.path.join(HERE, name + ".png"), "wb") as f:
            f.write(png)
        with open(os.path.join(HERE, name + ".json"), "w") as f:
            json.dump({"start": start, "goal": goal, "radius": radius}, f, indent=2)
            f.write("\n")
        print(f"{name}.png: {self.w}x{self.h} mm, start {start}, goal {goal} ({note})")


def lab():
    """An 1100 x 880 mm lab floor: benches along the walls, a table with legs, boxes."""
    g = Grid(1100, 880)
    g.block(0, 0, 1100, 12)
    g.block(0, 868, 1100, 880)
    g.block(0, 0, 12, 880)
    g.block(1088, 0, 1100, 880)
    g.block(12, 700, 420, 868)      # bench, top left
    g.block(700, 12, 1088, 160)     # bench, bottom right
    g.block(430, 380, 640, 520)     # central table
    for x, y in [(300, 250), (780, 420), (880, 600)]:
        g.disc(x, y, 45)            # chair bases
    g.rotated(230, 470, 80, 30, 35) # a box on the floor
    g.rotated(650, 700, 90, 25, -20)
    g.block(900, 300, 1088, 340)    # shelf
    g.save("lab", [70.0, 70.0], [1020.0, 800.0], 15.0, "lab floor")


def narrow():
    """Two rooms joined by a 70 mm passage through a thick wall."""
    g = Grid(800, 500)
    g.block(380, 0, 420, 215)
    g.block(380, 285, 420, 500)
    g.disc(200, 350, 60)
    g.disc(600, 150, 60)
    g.save("narrow", [60.0, 60.0], [740.0, 440.0], 15.0, "narrow passage, 70 mm gap")


def maze():
    """A 900 x 900 mm serpentine maze: 130 mm corridors, dead-end stubs."""
    g = Grid(900, 900)
    t = 20
    for i, x in enumerate([150, 300, 450, 600, 750]):
        if i % 2 == 0:
            g.block(x, 0, x + t, 750)      # open at the top
        else:
            g.block(x, 150, x + t, 900)    # open at the bottom
    for x0, y in [(170, 450), (320, 300), (470, 600), (620, 400)]:
        g.block(x0, y, x0 + 60, y + t)     # stubs into the corridors
    g.save("maze", [70.0, 70.0], [830.0, 830.0], 15.0, "serpentine maze")


def bugtrap():
    """A U-shaped trap opening away from the goal: greedy goal bias walks into it."""
    g = Grid(1000, 800)
    g.block(400, 200, 700, 230)   # bottom of the U
    g.block(400, 570, 700, 600)   # top of the U
    g.block(670, 200, 700, 600)   # back wall, facing the goal
    g.save("bugtrap", [550.0, 400.0], [900.0, 400.0], 15.0, "bug trap")


if __name__ == "__main__":
    lab()
    narrow()
    maze()
    bugtrap()
