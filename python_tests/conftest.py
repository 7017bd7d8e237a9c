"""Shared fixtures: repository paths, the example maps, and the `crrt` CLI binary."""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "maps"
MAP_NAMES = ["paper", "lab", "narrow", "maze", "bugtrap"]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def maps_dir() -> Path:
    return MAPS


@pytest.fixture(scope="session")
def lab():
    import crrt

    return crrt.GridMap.from_file(MAPS / "lab.png")


def _newest_source_mtime() -> float:
    files = [ROOT / "Cargo.toml", ROOT / "Cargo.lock"]
    files += [p for p in (ROOT / "crates").rglob("*") if p.suffix in (".rs", ".toml")]
    return max(p.stat().st_mtime for p in files if p.exists())


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `crrt` binary built from this checkout.

    ``CRRT_CLI`` may name a binary. Otherwise a ``target/{debug,release}/crrt`` newer
    than every Rust source is used (``cargo test --workspace`` leaves one in
    ``target/debug``), else ``cargo build -p crrt-cli --profile test`` builds it.
    Skipped when there is no cargo (e.g. an installed wheel without the sources).
    """
    env = os.environ.get("CRRT_CLI")
    if env:
        return Path(env)
    if not (ROOT / "Cargo.toml").exists():
        pytest.skip("the Rust sources are not available to build the crrt CLI")
    newest = _newest_source_mtime()
    for profile in ("debug", "release"):
        exe = ROOT / "target" / profile / "crrt"
        if exe.exists() and exe.stat().st_mtime > newest:
            return exe
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not available to build the crrt CLI")
    subprocess.run(
        [cargo, "build", "--quiet", "-p", "crrt-cli", "--profile", "test"],
        cwd=ROOT,
        check=True,
    )
    exe = ROOT / "target" / "debug" / "crrt"
    assert exe.exists(), exe
    return exe


def read_png_gray(path: Path) -> np.ndarray:
    """Decodes an 8-bit greyscale, non-interlaced PNG with the standard library only
    (an oracle independent of crrt's image decoder)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert (depth, colour, interlace) == (8, 0, 0), "test decoder handles 8-bit grey only"
    raw = zlib.decompress(idat)
    out = np.zeros((height, width), dtype=np.uint8)
    prev = np.zeros(width, dtype=np.int32)
    stride = width + 1
    for r in range(height):
        f = raw[r * stride]
        line = np.frombuffer(raw, dtype=np.uint8, count=width, offset=r * stride + 1).astype(
            np.int32
        )
        if f == 0:
            cur = line
        elif f == 1:
            cur = np.cumsum(line) % 256  # Sub: x + left, cumulative
        elif f == 2:
            cur = (line + prev) % 256
        else:
            cur = np.zeros(width, dtype=np.int32)
            for i in range(width):
                a = cur[i - 1] if i else 0
                b = prev[i]
                c = prev[i - 1] if i else 0
                if f == 3:
                    pred = (a + b) // 2
                else:  # Paeth
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[i] = (line[i] + pred) % 256
        out[r] = cur
        prev = cur
    return out

