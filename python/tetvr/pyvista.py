"""tetvr's volume in a PyVista scene: the plotter draws its opaque actors, tetvr
composites the exact volume into their colour and depth.

    import pyvista as pv, tetvr, tetvr.pyvista
    pl = pv.Plotter(off_screen=True)
    pl.add_mesh(body, color="white")                # the opaque scene, as usual
    vol = tetvr.pyvista.add_volume(pl, tetvr.read("post.vtk"), field="Pressure", tf="viridis")
    pl.screenshot("post.png")                       # the body inside the volume

``add_volume`` renders the plotter's opaque actors with its own camera
(VTK's render window, off screen or on), reads their colour and their
z-buffer (``vtkRenderWindow.GetRGBAPixelData`` and ``GetZbufferData``) with
the camera's clipping range, renders tetvr's volume with the same camera
(``camera_from_vtk``: position, focal point, view up, view angle, parallel
projection and scale) stopping each ray at the surface, and shows the
composite in the plotter: an image drawn 1:1 over the renderer's viewport,
in front of its 3D actors and behind its other 2D actors (text, scalar
bars). When the camera or the window size changes (``plotter.render()``,
the end of a mouse interaction) the volume is composited again; while the
camera moves, and after any change it has not seen, the plotter shows its
own scene without the volume rather than a stale one. ``vol.update()``
composites again after the scene itself changed.

``composite(plotter, renderer, tf)`` does one frame and returns tetvr's
premultiplied RGBA (H, W, 4) float32 image of the volume with the surfaces
in it (bit for bit ``renderer.render(camera, tf, zbuffer=..., clipping_range=...,
color_in=...)`` of the buffers ``opaque_buffers(plotter)`` reads), and
``over_scene`` puts it over the plotter's own picture as 8-bit RGB.

What takes part: the active renderer's visible opaque actors. Translucent
actors (opacity below 1, translucent textures or colours), volumes and 2D
actors are hidden while the depth is read (the z-buffer holds one surface
per pixel, so a translucent one cannot stop a ray exactly); translucent
actors are then covered by the composite. Only PyVista's and VTK's public
APIs are used. Requires PyVista (``pip install pyvista``).
"""
from __future__ import annotations

import math
import os
import warnings
from typing import Optional

import numpy as np

# Without a display VTK's wheel tries X first (and warns "bad X server connection") before its EGL
# window: go to EGL at once where X cannot work anyway (a choice the user's own setting overrides).
if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

try:
    import pyvista as _pv
    from vtkmodules.util import numpy_support as _vtk_np
    from vtkmodules.vtkCommonCore import vtkCommand, vtkFloatArray
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkRenderingCore import vtkActor2D, vtkImageMapper, vtkVolume
except ImportError as _e:  # pragma: no cover - what a user without PyVista sees
    raise ImportError(f"tetvr.pyvista needs PyVista (pip install pyvista): {_e}") from None

from . import Camera, Image, Mesh, Renderer

__all__ = ["camera_from_vtk", "camera_to_vtk", "opaque_buffers", "composite", "over_scene", "add_volume",
           "VolumeLayer"]


def _vtk_camera(camera):
    """A vtkCamera from a vtkCamera, a pyvista Camera, a vtkRenderer or a pyvista Plotter."""
    if hasattr(camera, "GetActiveCamera"):
        return camera.GetActiveCamera()
    if hasattr(camera, "renderer") and hasattr(camera.renderer, "GetActiveCamera"):
        return camera.renderer.GetActiveCamera()
    if hasattr(camera, "GetViewAngle"):
        return camera
    raise TypeError(f"expected a vtkCamera, a pyvista Camera, Renderer or Plotter, got {type(camera).__name__}")


def camera_from_vtk(camera, aspect: Optional[float] = None) -> Camera:
    """The tetvr Camera of a VTK camera (or a plotter's or renderer's active one), exactly: the same
    position, focal point, view up, view angle (vertical), projection and parallel scale. A
    horizontal view angle is turned into the vertical one for `aspect` (width / height). Camera
    settings tetvr's rays have no counterpart for (a window centre, a view shear, an off-axis or
    explicit projection, a model or user transform) raise ValueError naming them."""
    c = _vtk_camera(camera)
    odd = []
    if tuple(c.GetWindowCenter()) != (0.0, 0.0):
        odd.append(f"window center {tuple(c.GetWindowCenter())}")
    if tuple(c.GetViewShear()) != (0.0, 0.0, 1.0):
        odd.append(f"view shear {tuple(c.GetViewShear())}")
    if c.GetUseOffAxisProjection():
        odd.append("off-axis projection")
    if c.GetUseExplicitProjectionTransformMatrix():
        odd.append("an explicit projection matrix")
    if c.GetUserTransform() is not None or c.GetUserViewTransform() is not None:
        odd.append("a user transform")
    m = c.GetModelTransformMatrix()
    if any(m.GetElement(i, j) != (1.0 if i == j else 0.0) for i in range(4) for j in range(4)):
        odd.append("a model transform")
    if odd:
        raise ValueError(f"camera: tetvr's rays cannot follow {', '.join(odd)} (reset it on the VTK camera)")
    angle = float(c.GetViewAngle())
    if c.GetUseHorizontalViewAngle() and not c.GetParallelProjection():
        if aspect is None:
            raise ValueError("camera: a horizontal view angle needs the image's aspect (width / height)")
        angle = math.degrees(2.0 * math.atan(math.tan(math.radians(angle) / 2.0) / float(aspect)))
    return Camera(position=c.GetPosition(), focal_point=c.GetFocalPoint(), view_up=c.GetViewUp(), view_angle=angle,
                  parallel_projection=bool(c.GetParallelProjection()), parallel_scale=float(c.GetParallelScale()))


def camera_to_vtk(camera, vtk_camera) -> None:
    """Sets a VTK camera (or a plotter's or renderer's active one) to a tetvr Camera (or its dict)."""
    cam = camera if isinstance(camera, Camera) else Camera.from_dict(camera)
    c = _vtk_camera(vtk_camera)
    c.SetUseHorizontalViewAngle(False)
    c.SetPosition(*cam.position)
    c.SetFocalPoint(*cam.focal_point)
    c.SetViewUp(*cam.view_up)
    c.SetViewAngle(cam.view_angle)
    c.SetParallelProjection(cam.parallel_projection)
    c.SetParallelScale(cam.parallel_scale)
    if hasattr(c, "is_set"):  # a pyvista Camera: set, so PyVista's first render keeps it
        c.is_set = True
    if hasattr(vtk_camera, "reset_camera_clipping_range"):
        vtk_camera.reset_camera_clipping_range()
    elif hasattr(vtk_camera, "ResetCameraClippingRange"):
        vtk_camera.ResetCameraClippingRange()


def _renderer_of(plotter, renderer=None):
    ren = renderer if renderer is not None else plotter.renderer
    if not hasattr(ren, "GetActiveCamera"):
        raise TypeError(f"expected a pyvista Plotter (or a renderer of it), got {type(plotter).__name__}")
    return ren


def _ready(plotter, ren) -> None:
    """The camera PyVista would give the first render (its default view), set now: the frame read is
    then the one the plotter shows."""
    cam = getattr(ren, "camera", None)
    if cam is not None and hasattr(cam, "is_set") and not cam.is_set and hasattr(ren, "get_default_cam_pos"):
        ren.camera_position = ren.get_default_cam_pos()
        ren.ResetCamera()
    if plotter.render_window is None:
        raise RuntimeError("the plotter is closed (pass auto_close=False to show() to keep it)")


def _hidden_for_depth(ren, keep_hidden=()):
    """The visible props that must not take part in the depth pass: translucent ones, volumes, 2D actors."""
    out = []
    props = ren.GetViewProps()
    props.InitTraversal()
    for _ in range(props.GetNumberOfItems()):
        p = props.GetNextProp()
        if p is None or not p.GetVisibility():
            continue
        if p in keep_hidden or isinstance(p, (vtkActor2D, vtkVolume)) or p.HasTranslucentPolygonalGeometry():
            out.append(p)
    return out


def _floats(array: vtkFloatArray, h: int, w: int, c: int) -> np.ndarray:
    a = _vtk_np.vtk_to_numpy(array).reshape((h, w, c) if c > 1 else (h, w))
    return np.ascontiguousarray(a[::-1])  # VTK's row 0 is the bottom; ours the top


def opaque_buffers(plotter, renderer=None, _hide=()) -> dict:
    """Renders the plotter's opaque actors (its active renderer, or `renderer`) and reads them back:
    a dict of ``color`` (H, W, 4) float32 premultiplied RGBA (alpha 1 where a surface is, 0
    elsewhere), ``zbuffer`` (H, W) float32 window depth in [0, 1] (1: nothing), ``scene`` (H, W, 3)
    float32 the plotter's colour there (its background where nothing is drawn), ``clipping_range``,
    ``camera`` (a tetvr Camera) and ``size`` (W, H); rows from the top. Translucent actors,
    volumes and 2D actors are hidden while it renders, and shown again after."""
    ren = _renderer_of(plotter, renderer)
    _ready(plotter, ren)
    win = plotter.render_window
    hidden = _hidden_for_depth(ren, _hide)
    for p in hidden:
        p.SetVisibility(False)
    # Multisampling and FXAA blend each edge pixel's colour and depth with its neighbours': the pass
    # reads one surface per pixel centre, as tetvr's rays sample it (tested: MSAA x4 moves edge
    # depths by up to 0.2 of the sphere's radius).
    samples, fxaa = win.GetMultiSamples(), ren.GetUseFXAA()
    win.SetMultiSamples(0)
    ren.SetUseFXAA(False)
    try:
        win.Render()
        x0, y0 = ren.GetOrigin()
        w, h = ren.GetSize()
        z, c = vtkFloatArray(), vtkFloatArray()
        win.GetZbufferData(x0, y0, x0 + w - 1, y0 + h - 1, z)
        win.GetRGBAPixelData(x0, y0, x0 + w - 1, y0 + h - 1, 0, c)
        near, far = ren.GetActiveCamera().GetClippingRange()
        cam = camera_from_vtk(ren.GetActiveCamera(), aspect=w / h)
    finally:
        win.SetMultiSamples(samples)
        ren.SetUseFXAA(fxaa)
        for p in hidden:
            p.SetVisibility(True)
    zbuffer = _floats(z, h, w, 1)
    rgba = _floats(c, h, w, 4)
    drawn = zbuffer < 1.0
    color = np.zeros((h, w, 4), np.float32)
    color[drawn, :3] = rgba[drawn, :3]
    color[drawn, 3] = 1.0
    return {"color": color, "zbuffer": zbuffer, "scene": rgba[:, :, :3].copy(), "clipping_range": (near, far),
            "camera": cam, "size": (w, h)}


def composite(plotter, renderer: Renderer, tf=None, tf_rescale: bool = False, plotter_renderer=None,
              buffers: Optional[dict] = None) -> Image:
    """tetvr's volume composited into the plotter's opaque scene, for the plotter's camera and
    viewport size: tetvr's image (H, W, 4) float32 premultiplied RGBA, row 0 at the top, with the
    surfaces' colours in it (attenuated by the volume in front), transparent where neither is.
    `buffers`: what opaque_buffers() read (default: read now)."""
    if not isinstance(renderer, Renderer):
        raise TypeError(f"renderer: expected a tetvr.Renderer, got {type(renderer).__name__}")
    b = buffers if buffers is not None else opaque_buffers(plotter, plotter_renderer)
    return renderer.render(camera=b["camera"], tf=tf, size=b["size"], tf_rescale=tf_rescale, zbuffer=b["zbuffer"],
                           clipping_range=b["clipping_range"], color_in=b["color"])


def over_scene(image, buffers: dict) -> np.ndarray:
    """The composite over the plotter's own picture (its background where there is no surface), as
    (H, W, 3) uint8, rounded as tetvr's PNG output rounds."""
    a = np.asarray(image, np.float32).astype(np.float64)
    rgb = np.clip(a[:, :, :3] + (1.0 - a[:, :, 3:4]) * buffers["scene"].astype(np.float64), 0.0, 1.0)
    return np.floor(rgb * 255.0 + 0.5).astype(np.uint8)


class VolumeLayer:
    """A tetvr volume shown in a PyVista plotter (made by add_volume). ``renderer`` (the tetvr
    Renderer), ``tf``, ``image`` (the last composite: tetvr's float RGBA), ``rgb`` (what the plotter
    shows: uint8 (H, W, 3)), ``update()``, ``remove()``."""

    def __init__(self, plotter, renderer: Renderer, tf=None, tf_rescale: bool = False, plotter_renderer=None):
        self.plotter = plotter
        self.renderer = renderer
        self.tf = tf
        self.tf_rescale = tf_rescale
        self._ren = _renderer_of(plotter, plotter_renderer)
        self.image = None
        self.rgb = None
        self._seen = None  # the camera and size the composite was made for
        self._busy = False
        self._data = vtkImageData()
        self._mapper = vtkImageMapper()
        self._mapper.SetInputData(self._data)
        self._mapper.SetColorWindow(255.0)  # the 8-bit values as they are
        self._mapper.SetColorLevel(127.5)
        self.actor = vtkActor2D()
        self.actor.SetMapper(self._mapper)
        self.actor.SetPosition(0, 0)
        self.actor.SetVisibility(False)
        # In front of the 3D actors, behind the other 2D actors (text, scalar bars): first among them.
        others = [p for p in self._props() if isinstance(p, vtkActor2D)]
        for p in others:
            self._ren.RemoveViewProp(p)
        self._ren.AddViewProp(self.actor)
        for p in others:
            self._ren.AddViewProp(p)
        self._observers = [(self._ren, self._ren.AddObserver(vtkCommand.StartEvent, self._on_start))]
        iren = getattr(plotter, "iren", None)
        vtk_iren = getattr(iren, "interactor", None)
        if vtk_iren is not None:
            self._observers.append((vtk_iren, vtk_iren.AddObserver(vtkCommand.EndInteractionEvent, self._on_end)))
        plotter.add_on_render_callback(self._on_render)
        self.update()

    def _props(self):
        props = self._ren.GetViewProps()
        props.InitTraversal()
        return [props.GetNextProp() for _ in range(props.GetNumberOfItems())]

    def _view_key(self):
        c = self._ren.GetActiveCamera()
        return (tuple(c.GetPosition()), tuple(c.GetFocalPoint()), tuple(c.GetViewUp()), c.GetViewAngle(),
                c.GetParallelProjection(), c.GetParallelScale(), tuple(self._ren.GetSize()))

    def update(self) -> Image:
        """Composites the volume again for the plotter's current camera, size and opaque actors."""
        if self._busy:
            return self.image
        self._busy = True
        try:
            self.actor.SetVisibility(False)
            b = opaque_buffers(self.plotter, self._ren, _hide=(self.actor,))
            translucent = [p for p in _hidden_for_depth(self._ren, (self.actor,))
                           if not isinstance(p, (vtkActor2D, vtkVolume))]
            if translucent:
                warnings.warn(f"tetvr.pyvista: {len(translucent)} translucent actor(s) are not part of the "
                              "composite (only opaque actors stop the volume's rays)", stacklevel=2)
            self.image = composite(self.plotter, self.renderer, self.tf, self.tf_rescale, self._ren, buffers=b)
            self.rgb = over_scene(self.image, b)
            w, h = b["size"]
            self._data.SetDimensions(w, h, 1)
            scalars = _vtk_np.numpy_to_vtk(np.ascontiguousarray(self.rgb[::-1]).reshape(-1, 3), deep=True)
            self._data.GetPointData().SetScalars(scalars)
            self._data.Modified()
            self._seen = self._view_key()
            self.actor.SetVisibility(True)
        finally:
            self._busy = False
        return self.image

    def _stale(self) -> bool:
        return self._seen is not None and (self._view_key() != self._seen or not self.actor.GetVisibility())

    def _on_start(self, *_):
        # A render for a view the composite was not made for shows the scene alone, never a stale
        # volume (only update() shows the composite again).
        if not self._busy and self._seen is not None and self._view_key() != self._seen:
            self.actor.SetVisibility(False)

    def _on_render(self, plotter):
        if not self._busy and self._stale():
            self.update()
            plotter.render_window.Render()

    def _on_end(self, *_):
        if not self._busy and self._stale():
            self.update()
            self.plotter.render_window.Render()

    def remove(self) -> None:
        """Takes the volume out of the plotter."""
        for obj, tag in self._observers:
            obj.RemoveObserver(tag)
        self._observers = []
        # PyVista has no public call to remove one render callback: ours does nothing from now on.
        self._ren.RemoveViewProp(self.actor)
        self._seen = None


def add_volume(plotter, mesh, field: Optional[str] = None, tf=None, tf_rescale: bool = False,
               threads: Optional[int] = None, renderer=None, **options) -> VolumeLayer:
    """Adds tetvr's volume of `mesh` (a tetvr.Mesh, any PyVista dataset, or a tetvr.Renderer) to a
    PyVista plotter, composited with its opaque actors: one call. `field`, `tf`, `threads` and
    `options` as tetvr.Renderer and tetvr.render take them. Returns the VolumeLayer shown."""
    if isinstance(mesh, Renderer):
        r = mesh
    else:
        m = mesh if isinstance(mesh, Mesh) else Mesh.from_pyvista(mesh)
        r = Renderer(m, threads=threads, field=field, size=tuple(plotter.window_size), **options)
    return VolumeLayer(plotter, r, tf, tf_rescale, renderer)
