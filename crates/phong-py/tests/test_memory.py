"""Many renders do not grow the process: 3000 renders, RSS grows < 20 MB."""

import os
import sys

import numpy as np
import pytest

import phong


def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
def test_3000_renders_keep_the_memory_they_start_with(sphere):
    vertices, faces, _ = sphere
    renderer = phong.Renderer()
    scene = phong.Scene(width=96, height=64)
    scene.add_mesh(vertices, faces[::4])
    sources = ["demo", scene]

    def one(i):
        frame = renderer.render(sources[i % 2], azimuth=i % 360, width=96, height=64, outputs=("color", "depth", "triangle_id"))
        assert frame.color.shape == (64, 96, 3)
        if i % 97 == 0:
            assert np.isfinite(frame.depth).any()

    for i in range(200):
        one(i)
    before = rss()
    for i in range(3000):
        one(i)
    grown = rss() - before
    assert grown < 20 * 2**20, f"RSS grew {grown / 2**20:.1f} MB over 3000 renders"
