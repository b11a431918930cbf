"""One Renderer shared by several Python threads at once (render, set_scalars,
render(size=) racing; renders release the GIL): its lock serialises the calls,
so nothing crashes and every frame is one of the images a lone call gives,
bit for bit, at the size that call asked for."""
import threading

import numpy as np

import tetvr


def test_threads_racing_on_one_renderer(post_path):
    t = tetvr.read(post_path).tetrahedra("Pressure")
    s = t.scalars()
    mesh = tetvr.Mesh(t.points(), t.tets(), point_data={"Pressure": s, "twice": 2 * s + 1})
    sizes = [(40, 32), (24, 56), (48, 48)]
    fields = ["Pressure", "twice"]
    want = {(f, z): np.asarray(tetvr.render(mesh, field=f, view="+x", size=z, threads=1)) for f in fields for z in sizes}
    r = tetvr.Renderer(mesh, field="Pressure", size=(16, 16), threads=2)
    errors, frames = [], [0]
    lock = threading.Lock()

    def worker(k):
        try:
            for i in range(24):
                z = sizes[(i + k) % len(sizes)]
                if (i + k) % 4 == 3:
                    r.set_scalars(field=fields[(i // 4 + k) % 2])
                    continue
                img = np.asarray(r.render(view="+x", size=z))
                assert img.shape == (z[1], z[0], 4), f"asked {z}, got {img.shape}"
                assert any(np.array_equal(img, want[(f, z)]) for f in fields), f"thread {k}: a mixed frame at {z}"
                with lock:
                    frames[0] += 1
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(f"thread {k}: {type(e).__name__}: {e}")

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    # Property reads race the renders too.
    for _ in range(50):
        assert r.field in fields and len(r.scalar_range) == 2 and r.size in sizes + [(16, 16)]
    for th in threads:
        th.join(timeout=300)
    assert not any(th.is_alive() for th in threads), "a thread did not finish (deadlock?)"
    assert not errors, "\n".join(errors)
    assert frames[0] == 4 * 18
    # Afterwards the renderer is as a lone caller leaves it.
    r.set_scalars(field="twice")
    assert np.array_equal(np.asarray(r.render(view="+x", size=(48, 48))), want[("twice", (48, 48))])
