"""The GIL is released while posing, and one engine is shared by threads: poses from several
threads at once give exactly what one thread gives."""

import concurrent.futures as cf

import numpy as np

import axdeform
from conftest import EXAMPLES


def test_threads_posing_at_once_give_what_one_thread_gives(engine):
    rig = axdeform.Rig.load(EXAMPLES / "fish" / "swim.json")
    fish = axdeform.Mesh.load(EXAMPLES / "fish" / "fish.obj")
    rod = axdeform.Mesh.load(EXAMPLES / "rod" / "rod.obj")
    scenes = [axdeform.Scene(fish, rig), axdeform.Scene(fish, rig),
              axdeform.Scene(rod, axdeform.Rig.load(EXAMPLES / "rod" / "handles.json"))]
    jobs = [(s, t) for s in range(len(scenes)) for t in np.linspace(0, 1, 8)]
    alone = {job: engine.pose(scenes[job[0]], time=float(job[1])) for job in jobs}
    with cf.ThreadPoolExecutor(max_workers=6) as pool:
        for _ in range(3):
            futures = {pool.submit(engine.pose, scenes[s], time=float(t)): (s, t) for s, t in jobs}
            for f in cf.as_completed(futures):
                assert np.array_equal(f.result(), alone[futures[f]]), f"scene {futures[f][0]} at {futures[f][1]}"


def test_pose_frames_from_threads_is_each_threads_own(engine):
    rig = axdeform.Rig.load(EXAMPLES / "fish" / "swim.json")
    scene = axdeform.Scene(axdeform.Mesh.load(EXAMPLES / "fish" / "fish.obj"), rig)
    a, b = np.linspace(0, 0.5, 5), np.linspace(0.5, 1, 5)
    want = (engine.pose_frames(scene, a), engine.pose_frames(scene, b))
    with cf.ThreadPoolExecutor(max_workers=2) as pool:
        for _ in range(3):
            fa, fb = pool.submit(engine.pose_frames, scene, a), pool.submit(engine.pose_frames, scene, b)
            assert np.array_equal(fa.result(), want[0]) and np.array_equal(fb.result(), want[1])
