"""tetvr.pyvista: tetvr's volume in a PyVista scene, off screen (VTK's EGL
window on Mesa's software rasteriser; no display, no GPU).

Checks: the camera conversion is exact both ways, and the z-buffer read from
the plotter gives each pixel's distance to an analytic sphere (so camera,
clipping range and rows agree); the bridge's image equals tetvr's render with
the same depth image, bit for bit; an opaque PyVista plane on a grid plane of
a box cuts the volume as the box clipped there (an independent reference);
what the plotter shows is that image over its own scene, pixel for pixel; a
moved camera composites again; translucent actors are left out with a
warning."""
import os

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")  # no X here: EGL, without the X warning

import tetvr  # noqa: E402
import tetvr.pyvista as tpv  # noqa: E402

from test_geometry import TF, box  # noqa: E402

SIZE = (64, 48)


def plotter():
    pl = pv.Plotter(off_screen=True, window_size=SIZE)
    pl.set_background("white")
    return pl


def look(pl, position, focal_point=(0.5, 0.5, 0.5), up=(0, 0, 1), parallel=False, scale=0.8):
    tpv.camera_to_vtk(tetvr.Camera(position=position, focal_point=focal_point, view_up=up, view_angle=30.0,
                                   parallel_projection=parallel, parallel_scale=scale), pl)


def rays(cam, w, h):
    """Origins and unit directions of tetvr's rays (camera.hpp), (h, w, 3) each."""
    pos, fp, up = (np.array(v, float) for v in (cam.position, cam.focal_point, cam.view_up))
    d = fp - pos
    d /= np.linalg.norm(d)
    r = np.cross(d, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, d)
    i, j = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    nx, ny = 2 * i / w - 1, 1 - 2 * j / h
    if cam.parallel_projection:
        s = cam.parallel_scale
        o = pos + (nx[..., None] * s * w / h) * r + (ny[..., None] * s) * u
        return o, np.broadcast_to(d, o.shape)
    t = np.tan(np.radians(cam.view_angle) / 2)
    v = d + (nx[..., None] * t * w / h) * r + (ny[..., None] * t) * u
    return np.broadcast_to(pos, v.shape), v / np.linalg.norm(v, axis=-1)[..., None]


def test_camera_both_ways_exactly():
    pl = plotter()
    cam = tetvr.Camera(position=(1.25, -3.5, 2.0), focal_point=(0.1, 0.2, 0.3), view_up=(0, 0, 1), view_angle=37.5,
                       parallel_projection=True, parallel_scale=1.75)
    tpv.camera_to_vtk(cam, pl)
    back = tpv.camera_from_vtk(pl)
    c = pl.renderer.GetActiveCamera()
    assert back.position == cam.position and back.focal_point == cam.focal_point
    assert back.view_angle == cam.view_angle and back.parallel_projection and back.parallel_scale == 1.75
    assert np.allclose(back.view_up, c.GetViewUp(), atol=0, rtol=0)  # VTK's own (orthogonalised) up
    c.SetUseHorizontalViewAngle(True)
    c.SetParallelProjection(False)
    c.SetViewAngle(60.0)
    v = tpv.camera_from_vtk(c, aspect=2.0)  # tan(30 deg) / 2 vertically
    assert abs(np.tan(np.radians(v.view_angle) / 2) - np.tan(np.radians(30.0)) / 2) < 1e-15
    with pytest.raises(ValueError, match="aspect"):
        tpv.camera_from_vtk(c)
    c.SetUseHorizontalViewAngle(False)
    c.SetWindowCenter(0.1, 0.0)
    with pytest.raises(ValueError, match="window center"):
        tpv.camera_from_vtk(pl)
    pl.close()


@pytest.mark.parametrize("parallel", [True, False])
def test_zbuffer_is_the_distance_to_a_sphere(parallel):
    """The plotter's depth converted by tetvr is each ray's distance to the sphere, with MSAA on in the
    plotter (the depth pass turns it off): camera, clipping range and rows all agree."""
    pl = plotter()
    pl.enable_anti_aliasing("msaa", multi_samples=4)
    pl.add_mesh(pv.Sphere(radius=0.4, center=(0.5, 0.5, 0.5), theta_resolution=180, phi_resolution=180), color="white")
    look(pl, (3.0, 1.0, 1.2), parallel=parallel, scale=0.6)
    b = tpv.opaque_buffers(pl)
    assert b["size"] == SIZE and pl.render_window.GetMultiSamples() == 4
    w, h = SIZE
    o, d = rays(b["camera"], w, h)
    oc = o - 0.5
    bq = (oc * d).sum(-1)
    disc = bq * bq - ((oc * oc).sum(-1) - 0.16)
    hit = disc > 1e-4  # away from the silhouette, where the tessellation and the sphere differ in coverage
    t = -bq - np.sqrt(np.where(hit, disc, 0))
    # tetvr's own conversion of the z-buffer: the depth where an opaque surface stops the ray.
    r = tetvr.Renderer(box(2), size=SIZE)
    _, depth = r.render(camera=b["camera"], tf={"colors": [[0, 0, 0, 0], [3, 0, 0, 0]], "opacity": [[0, 0], [3, 0]],
                                                "unit_distance": 1.0},
                        zbuffer=b["zbuffer"], clipping_range=b["clipping_range"], depth_out=0.5)
    drawn = b["zbuffer"] < 1
    assert (drawn == ~np.isinf(depth)).all()
    assert drawn[hit].all() and hit.sum() > 300
    err = np.abs(depth[hit] - t[hit])
    assert err.max() < 2e-3, err.max()  # the 180-gon's sag: 0.4 * (1 - cos(pi / 180)) = 6e-5, steeper at the rim
    pl.close()


@pytest.fixture
def scene():
    """An opaque sphere in a box's volume, seen from outside."""
    pl = plotter()
    pl.add_mesh(pv.Sphere(radius=0.3, center=(0.5, 0.5, 0.5)), color="tomato")
    look(pl, (2.6, -1.4, 1.9))
    yield pl
    pl.close()


def test_bridge_equals_render_with_the_same_depth_bit_for_bit(scene):
    r = tetvr.Renderer(box(), size=SIZE, threads=2)
    img = tpv.composite(scene, r, TF)
    b = tpv.opaque_buffers(scene)  # read again: the same frame
    ref = r.render(camera=tpv.camera_from_vtk(scene), tf=TF, size=SIZE, zbuffer=b["zbuffer"],
                   clipping_range=scene.renderer.GetActiveCamera().GetClippingRange(), color_in=b["color"])
    assert img.dtype == np.float32 and img.shape == (SIZE[1], SIZE[0], 4)
    assert np.array_equal(img, ref)
    plain = r.render(camera=tpv.camera_from_vtk(scene), tf=TF, size=SIZE)
    drawn = b["zbuffer"] < 1
    assert drawn.sum() > 100 and not np.array_equal(img[drawn], plain[drawn])  # the sphere is in it
    assert np.array_equal(img[~drawn], plain[~drawn])  # elsewhere the volume alone


@pytest.mark.parametrize("parallel", [True, False])
def test_plane_cuts_the_volume_as_the_clipped_box(parallel):
    """An opaque, unlit PyVista plane at x = 0.5 (a grid plane of the box) seen from +x: tetvr's image
    is the box clipped at x = 0.5 composited over the plane's colour (the reference shares no
    depth code with the cut)."""
    pl = plotter()
    pl.add_mesh(pv.Plane(center=(0.5, 0.5, 0.5), direction=(1, 0, 0), i_size=4, j_size=4), color=(0.2, 0.4, 0.6),
                lighting=False)
    look(pl, (3.0, 0.5, 0.5), parallel=parallel, scale=0.75)
    r = tetvr.Renderer(box(), size=SIZE, threads=2)
    b = tpv.opaque_buffers(pl)
    assert (b["zbuffer"] < 1).all()  # the plane fills the view
    img = tpv.composite(pl, r, TF, buffers=b)
    front = tetvr.render(box(lo_x=0.5), camera=b["camera"], tf=TF, size=SIZE, threads=2)
    want = front + (1 - front[..., 3:4]) * b["color"]
    err = np.abs(img.astype(np.float64) - want).max()
    assert front[..., 3].max() > 0.2 and err < 2e-5, err
    pl.close()


def test_add_volume_shows_the_composite_and_follows_the_camera(scene):
    scene.disable_anti_aliasing()  # below, the plotter's own picture is compared with the depth pass's
    scene.add_text("label", font_size=8, color="black")
    vol = tpv.add_volume(scene, box(), field="f", tf=TF, threads=2)
    shown = scene.screenshot(return_img=True)
    b = tpv.opaque_buffers(scene, _hide=(vol.actor,))
    assert np.array_equal(vol.image, tpv.composite(scene, vol.renderer, TF, buffers=b))
    want = tpv.over_scene(vol.image, b)
    differ = (shown != want).any(axis=2)
    # The label (a 2D actor, drawn over the volume) is the only difference.
    assert 0 < differ.sum() < 0.1 * differ.size, differ.sum()
    before = vol.image.copy()
    look(scene, (2.0, 2.4, -1.0))
    scene.render()  # PyVista's render: the volume follows
    assert not np.array_equal(vol.image, before)
    b = tpv.opaque_buffers(scene, _hide=(vol.actor,))
    assert np.array_equal(vol.image, tpv.composite(scene, vol.renderer, TF, buffers=b))
    # A camera moved behind PyVista's back and the window rendered by VTK alone (as an interactor
    # does while the mouse drags): the plotter shows its scene without the volume, never the
    # composite of the old view.
    scene.renderer.GetActiveCamera().Azimuth(40)
    scene.render_window.Render()
    stale = scene.screenshot(return_img=True)
    assert not vol.actor.GetVisibility()
    b = tpv.opaque_buffers(scene, _hide=(vol.actor,))
    plain = np.floor(b["scene"].astype(np.float64) * 255 + 0.5).astype(np.uint8)
    assert (stale != plain).any(axis=2).sum() <= differ.sum()  # the label alone
    scene.render()
    assert vol.actor.GetVisibility()
    vol.remove()
    assert not np.array_equal(scene.screenshot(return_img=True)[~differ], shown[~differ])


def test_translucent_actors_are_left_out(scene):
    scene.add_mesh(pv.Cube(center=(0.5, 0.5, 0.5), x_length=3, y_length=3, z_length=3), opacity=0.3)
    with pytest.warns(UserWarning, match="1 translucent actor"):
        vol = tpv.add_volume(scene, box(), tf=TF)
    b = tpv.opaque_buffers(scene, _hide=(vol.actor,))
    # The cube would cover every pixel; the sphere alone is in the depth.
    assert 0 < (b["zbuffer"] < 1).sum() < 0.5 * b["zbuffer"].size
