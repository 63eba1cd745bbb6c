"""Beyond one process: 32 views on a Dask LocalCluster of two worker
processes are the loop's images."""

import numpy as np
import pytest

import phong

VIEWS = [dict(azimuth=11.25 * i, elevation=20, width=128, height=96, threads=1) for i in range(32)]


def view(source, options):
    return phong.render(source, outputs=("color", "depth"), **options)


def test_a_local_cluster_gives_the_loops_images(sphere):
    distributed = pytest.importorskip("distributed")
    vertices, faces, _ = sphere
    scene = phong.Scene()
    scene.add_mesh(vertices * [1.5, 1.0, 0.6], faces)
    loop = [view(scene, v) for v in VIEWS]
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as cluster, distributed.Client(cluster) as client:
        # the scene travels to the workers pickled, once
        shared = client.scatter(scene, broadcast=True)
        futures = [client.submit(view, shared, v, pure=False) for v in VIEWS]
        frames = client.gather(futures)
        workers = {w for who in client.who_has(futures).values() for w in who}
    assert len(workers) == 2, workers
    for v, a, b in zip(VIEWS, loop, frames):
        assert np.array_equal(a.color, b.color), v
        assert np.array_equal(a.depth, b.depth), v


def test_a_frame_pickles():
    import pickle

    frame = phong.render("demo", width=48, height=32, outputs=("color", "depth", "mask"))
    again = pickle.loads(pickle.dumps(frame))
    assert again.outputs == frame.outputs
    assert np.array_equal(again.color, frame.color) and np.array_equal(again.depth, frame.depth)
