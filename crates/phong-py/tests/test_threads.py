"""One Renderer from several threads: each call's own image, the GIL
released while it draws, and calls not queued behind each other."""

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import phong

VIEWS = [dict(azimuth=a, elevation=e, width=160, height=120, threads=1) for a in range(0, 360, 45) for e in (-20, 30)]


def test_threads_give_the_loops_images():
    renderer = phong.Renderer()
    loop = [phong.render("demo", outputs=("color", "depth"), **v) for v in VIEWS]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda v: renderer.render("demo", outputs=("color", "depth"), **v), VIEWS * 2))
    for i, frame in enumerate(threaded):
        assert np.array_equal(frame.color, loop[i % len(VIEWS)].color), VIEWS[i % len(VIEWS)]
        assert np.array_equal(frame.depth, loop[i % len(VIEWS)].depth)


def test_the_gil_is_released_while_drawing():
    """Python code runs in another thread while a render is under way."""
    ticks, done = [0], threading.Event()

    def count():
        while not done.is_set():
            ticks[0] += 1

    counter = threading.Thread(target=count)
    counter.start()
    try:
        before = ticks[0]
        phong.render("demo", width=1280, height=720, samples=4, threads=1)
        during = ticks[0] - before
    finally:
        done.set()
        counter.join()
    # with the GIL held for the whole render the counter would be stopped
    # for all of it but the switch interval's slices at each end
    assert during > 10_000, during


def test_a_small_render_is_not_queued_behind_a_large_one():
    """A tiny render started after a large one, on the same Renderer,
    finishes first: the calls run side by side, not one after the other."""
    renderer = phong.Renderer()
    order, started = [], threading.Event()

    def large():
        started.set()
        renderer.render("demo", width=1920, height=1080, samples=8, threads=1)
        order.append("large")

    thread = threading.Thread(target=large)
    thread.start()
    started.wait()
    for _ in range(3):
        renderer.render("demo", width=16, height=16, threads=1)
    order.append("small")
    thread.join()
    assert order == ["small", "large"]
