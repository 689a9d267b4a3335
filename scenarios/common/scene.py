"""The rig's picture, shared by scenarios.nominal (static snapshot, solution file),
scenarios.render (frames, animations) and scenarios.view (interactive replay): cameras, the
raytraced scene of the model at a state with its contact-force arrows and labels, image, GIF, MP4,
STL and VTK writers, the Exudyn solution file, and reading a run folder back.

The pictures are drawn by Exudyn's software raytracer (no display, no OpenGL). Every coordinate's
deviation from the static equilibrium is multiplied by a magnification before it is drawn.
"""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from scenarios.common import safe_write

CAMERAS = {
    # name: direction from the target to the viewer (world axes), target point (world axes, drawn at
    # the picture's centre), zoom = half the visible height (m); the picture's up is +z (top view:
    # see camera_rotation)
    "side": dict(view=(0.0, -1.0, 0.0), centre=(0.0, 0.0, 0.1), zoom=1.5,
                 text="side view of the cradle from the right (-y side), x forward to the right"),
    "front": dict(view=(1.0, 0.0, 0.0), centre=(0.0, 0.0, 0.0), zoom=1.5,
                  text="front view from +x: the front wheelset on its rollers, y (left) to the left"),
    "iso": dict(view=(1.0, -1.2, 0.9), centre=(0.05, 0.1, -0.2), zoom=1.9,
                text="isometric view from front right above"),
    "top": dict(view=(0.0, 0.0, 1.0), centre=(0.0, 0.0, 0.0), zoom=3.0, text="top view, x to the right"),
    "cradle": dict(view=(0.0, -1.0, 0.0), centre=(0.84, 0.0, -0.3), zoom=0.8,
                   text="close-up of the front right wheel on its two rollers"),
}
FORCE_SCALE = 0.4 / 50e3       # arrow length per newton: 0.4 m for 50 kN
ARROW_OFFSET = 0.11          # arrows drawn this far outside the contact point (m)
LABEL_Y = 1.25               # force labels drawn at |y| = 1.25 m: outside wheels, rollers, shafts and
#                              pedestals (|y| <= 1.16 m), so no body hides them in the side/iso views
LABEL_X = 0.62               # ... and this far fore or aft of their wheelset's centre (m)
LABEL_DZ = 0.08              # ... above the height of their contact point (clear of the rail and its base)
LABEL_WIDTH = 0.3            # the length of a label such as "32.8 kN" in the side view (60 px at 212 px/m)
SOLUTION_FILE = "solution.txt"
MAX_SIZE = 4000


def camera_rotation(name):
    """Model-view rotation: columns are the picture's right, up and towards-viewer axes in world axes."""
    back = np.asarray(CAMERAS[name]["view"], dtype=float)
    back /= np.linalg.norm(back)
    up = np.array([0.0, 0.0, 1.0]) if abs(back[2]) < 0.99 else np.array([0.0, 1.0, 0.0])
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    return np.column_stack([right, up, back])


def apply_camera(renderer, camera, size=None):
    """Point Exudyn's renderer (OpenGL or raytracer) along `camera` at its world target point.

    Exudyn's render state takes the centre point in the rotated (view) frame, so the world
    target is rotated into it: centerPoint = R^T target (checked: the target lands at the
    picture's centre). size (w, h): the raytracer's picture size (the render window setting
    only counts at its first picture)."""
    cam = CAMERAS[camera]
    R = camera_rotation(camera)
    st = renderer.GetState()
    if size is not None:
        st["currentWindowSize"] = [int(size[0]), int(size[1])]
    st["modelRotation"] = R
    st["centerPoint"] = list(R.T @ np.asarray(cam["centre"], dtype=float))
    st["zoom"] = cam["zoom"]
    renderer.SetState(st)


def parse_cameras(text):
    names = [c.strip() for c in (text.split(",") if isinstance(text, str) else text) if c.strip()]
    bad = [c for c in names if c not in CAMERAS]
    if bad or not names:
        raise ValueError(f"unknown camera {', '.join(bad) or '(none given)'}; choose from "
                         f"{', '.join(CAMERAS)}")
    return names


def parse_size(text):
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise ValueError(f"size must be WIDTHxHEIGHT in pixels (e.g. 800x600), got {text!r}") from None
    if not (16 <= w <= MAX_SIZE and 16 <= h <= MAX_SIZE):
        raise ValueError(f"size must lie between 16 and {MAX_SIZE} pixels per side, got {w}x{h}")
    return w, h


def check_magnification(mag):
    if not (isinstance(mag, (int, float)) and math.isfinite(mag) and mag > 0):
        raise ValueError(f"magnification must be a finite number > 0, got {mag!r}")
    return float(mag)


# ----------------------------------------------------------------------------------------------
class Scene:
    """The bogie model with the rig drawn as ground graphics, ready for headless rendering.

    Rollers (turning at V / roller_radius), their shafts and pedestals, rails under rail supports,
    contact normal-force arrows with labels (from the contact records at the true state).
    """

    def __init__(self, model, q_static=None, arrows=True, on_draw=None):
        import exudyn as exu
        from exudyn.itemInterface import ObjectGround, VObjectGround
        self.exu, self.model, self.arrows = exu, model, arrows
        self.on_draw = on_draw       # called once per redraw (scenarios.view counts frames with it)
        self.p = p = model.p
        self.q_static = np.array(model.q_static if q_static is None else q_static, dtype=float)
        self.omega_roller = model.V / p.roller_radius
        self.forces = None           # list of (point, direction, N) for the arrows
        self.static_graphics = self._rig_graphics()
        mbs = model.mbs
        mbs.AddObject(ObjectGround(visualization=VObjectGround(
            graphicsDataUserFunction=self._ground_graphics)))
        mbs.Assemble()
        vs = model.SC.visualizationSettings
        vs.general.showSolverInformation = False
        vs.general.showSolverTime = False
        vs.general.renderWindowString = ""
        vs.view0.scene.drawWorldBasis = False
        vs.view0.scene.drawCoordinateSystem = False
        vs.view0.window.showComputationInfo = False
        vs.nodes.show = False
        vs.markers.show = False
        vs.loads.show = False
        vs.sensors.show = False
        vs.connectors.show = True
        vs.connectors.defaultColor = [0.1, 0.5, 0.1, 1.0]
        vs.connectors.springNumberOfWindings = 6
        vs.connectors.defaultSize = 0.12
        self._view_initialised = False
        self.static_forces_text = self._static_forces_text() if arrows else ""
        self.set_state(self.q_static, np.zeros_like(self.q_static), 0.0)

    # --- geometry -----------------------------------------------------------------------------
    def _supports(self):
        from contact.geometry import ROLLER
        for wc in self.model.contacts:
            lay = wc.layout
            for k in range(len(lay.kind)):
                yield lay, k, int(lay.kind[k]) == ROLLER

    def _rig_graphics(self):
        """Static ground geometry: rails, roller shafts, pedestals, base plates."""
        import exudyn.graphics as gfx
        g = []
        pedestal_done = set()
        for lay, k, is_roller in self._supports():
            c = lay.centre[k]
            if is_roller:
                key = round(float(c[0]), 6)
                if key not in pedestal_done:   # one shaft + two bearing blocks per roller pair
                    pedestal_done.add(key)
                    g.append(gfx.Cylinder(pAxis=[c[0], -1.05, c[2]], vAxis=[0, 2.1, 0], radius=0.06,
                                          color=gfx.color.darkgrey, nTiles=24))
                    for y in (1.1, -1.1):   # bearing pedestals below the shaft ends
                        g.append(gfx.Brick(centerPoint=[c[0], y, c[2] - 0.15], size=[0.12, 0.1, 0.25],
                                           color=gfx.color.grey))
            else:
                top = c[2] + lay.rc[k]
                y = c[1]
                g.append(gfx.Brick(centerPoint=[c[0], y, top - 0.025], size=[1.6, 0.07, 0.05],
                                   color=gfx.color.lightgrey))          # head
                g.append(gfx.Brick(centerPoint=[c[0], y, top - 0.1], size=[1.6, 0.017, 0.1],
                                   color=gfx.color.grey))               # web
                g.append(gfx.Brick(centerPoint=[c[0], y, top - 0.165], size=[1.6, 0.15, 0.03],
                                   color=gfx.color.grey))               # foot
                g.append(gfx.Brick(centerPoint=[c[0], 0.0, top - 0.21], size=[1.6, 2.3, 0.06],
                                   color=[0.55, 0.5, 0.45, 1.0]))       # base slab
        zmin = min([lay.centre[k][2] - (lay.radius[k] if r else 0.3) for lay, k, r in self._supports()])
        g.append(gfx.Brick(centerPoint=[0.0, 0.0, zmin - 0.2], size=[3.4, 2.6, 0.05],
                           color=[0.8, 0.8, 0.78, 1.0]))                # floor of the rig hall
        return g

    def _roller_graphics(self, t):
        """The rollers at their spin angle (alternating colour shows the rotation); the last
        time's graphics are kept (the static pictures redraw the same time several times)."""
        memo = getattr(self, "_roller_memo", None)
        if memo is not None and memo[0] == t:
            return memo[1]
        g = self._build_roller_graphics(t)
        self._roller_memo = (t, g)
        return g

    def _build_roller_graphics(self, t):
        import exudyn.graphics as gfx
        from exudyn.rigidBodyUtilities import RotationMatrixY
        g = []
        R = np.asarray(RotationMatrixY(-self.omega_roller * t))  # surface moves backwards on top
        for lay, k, is_roller in self._supports():
            if not is_roller:
                continue
            c = np.asarray(lay.centre[k], dtype=float)
            width = 0.16
            cyl = gfx.Cylinder(pAxis=[0, -width / 2, 0], vAxis=[0, width, 0], radius=float(lay.radius[k]),
                               color=[0.75, 0.75, 0.8, 1.0], alternatingColor=[0.35, 0.35, 0.4, 1.0],
                               nTiles=32)
            g.append(gfx.Move(cyl, c, R))
        return g

    def _arrows(self):
        """(start, vector, N, label point or None) of every contact normal-force arrow."""
        out = []
        for P, d, N, sigma in self.forces or []:
            if N <= 0:
                continue
            length = N * FORCE_SCALE
            P = P + np.array([0.0, sigma * ARROW_OFFSET, 0.0])   # outside the wheel's face
            start = P - d * length
            at = None
            if sigma < 0:   # labels on the right wheel only (the side view looks at it)
                # beside the wheel on the contact's side (fore or aft of its wheelset), at the
                # contact's height: clear of the wheel, its rollers and the other labels
                x_ws = math.copysign(self.model.p.half_wheelbase, P[0])
                side = math.copysign(1.0, P[0] - x_ws) if abs(P[0] - x_ws) > 0.02 else \
                    math.copysign(1.0, x_ws)
                at = np.array([x_ws + side * LABEL_X, sigma * LABEL_Y, P[2] + LABEL_DZ])
                if side < 0:
                    at[0] -= LABEL_WIDTH      # the text runs towards +x from its anchor
            out.append((start, d * length, N, at))
        return out

    def label_points(self):
        """Where the force labels are drawn (m) and their texts."""
        return [(at, f"{N / 1e3:.1f} kN") for _, _, N, at in self._arrows() if at is not None]

    def _arrow_graphics(self):
        """The force arrows and labels of `forces` (kept until the forces change)."""
        memo = getattr(self, "_arrow_memo", None)
        if memo is not None and memo[0] is self.forces:
            return memo[1]
        g = self._build_arrow_graphics()
        self._arrow_memo = (self.forces, g)
        return g

    def _build_arrow_graphics(self):
        import exudyn.graphics as gfx
        g = []
        for start, vec, N, at in self._arrows():
            g.append(gfx.Arrow(pAxis=list(start), vAxis=list(vec), radius=0.008,
                               color=gfx.color.red, headFactor=2.5, headStretch=3, nTiles=12))
            if at is not None:
                g.append(gfx.Text(point=list(at), text=f"{N / 1e3:.1f} kN", color=gfx.color.red))
        return g

    def _ground_graphics(self, mbs, itemNumber):
        t = mbs.systemData.GetTime(self.exu.ConfigurationType.Visualization)
        g = list(self.static_graphics) + self._roller_graphics(t)
        if self.arrows:
            g += self._arrow_graphics()
        if self.on_draw is not None:
            self.on_draw()
        return g

    # --- state --------------------------------------------------------------------------------
    def _contact_forces(self, q, qt):
        """Normal forces and their directions (on the wheel) at the true state (q, qt)."""
        from model.statics import ode2_rhs
        model, p = self.model, self.p
        ode2_rhs(model, q, qt)
        out = []
        for wc, rec in zip(model.contacts, model.contact_loads.records):
            lay = wc.layout
            cg = 1.0 / math.sqrt(1.0 + p.conicity ** 2)
            for k in range(len(lay.kind)):
                a, s = lay.alpha[k], lay.sigma[k]
                er = np.array([math.sin(a), 0.0, -math.cos(a)])
                n = -(er + s * p.conicity * np.array([0.0, 1.0, 0.0])) * cg   # points into the wheel
                out.append((np.array(rec[k, 10:13], dtype=float), n, float(rec[k, 0]), float(s)))
        return out

    def _static_forces_text(self):
        """The normal forces at the static equilibrium, per support kind (the yardstick for labels)."""
        f = self._contact_forces(self.q_static, np.zeros_like(self.q_static))
        kinds = [is_roller for _, _, is_roller in self._supports()]
        parts = []
        for roller, name in ((True, "roller"), (False, "rail")):
            n = [N for (_, _, N, _), k in zip(f, kinds) if k == roller]
            if n:
                parts.append(f"{name} contacts {min(n) / 1e3:.1f}" + (f"-{max(n) / 1e3:.1f}"
                             if max(n) - min(n) > 50 else "") + " kN")
        return "at equilibrium: " + ", ".join(parts)

    def deviation_note(self, q, magnification):
        """Words for a frame far from equilibrium: which coordinates deviate and what x mag makes of it."""
        from model.bogie import STATE_NAMES
        dq = np.asarray(q, dtype=float) - self.q_static
        big = [(n, v) for n, v in zip(STATE_NAMES, dq) if abs(v) > 1e-7]
        if not big:
            return ""
        fmt = lambda n, v: (f"{n} {v * 1e3:+.2g} mrad" if n.startswith(("phi", "psi", "theta"))  # noqa: E731
                            else f"{n} {v * 1e3:+.2g} mm")
        return ", ".join(fmt(n, v) for n, v in big[:4])

    def set_state(self, q, qt, t, magnification=1.0):
        """Visualization state: q_static + magnification * (q - q_static); forces at the true q."""
        exu = self.exu
        q, qt = np.asarray(q, dtype=float), np.asarray(qt, dtype=float)
        if self.arrows:
            self.forces = self._contact_forces(q, qt)
        qv = self.q_static + check_magnification(magnification) * (q - self.q_static)
        sd = self.model.mbs.systemData
        # a redraw outside a solver copies the current state into the visualization state (checked
        # with Exudyn 1.13.6), so both are set; the model is used for pictures only afterwards
        self.model.put_state(qv, qt, ("Current", "Visualization"))
        for cfg in (exu.ConfigurationType.Current, exu.ConfigurationType.Visualization):
            sd.SetTime(float(t), cfg)

    # --- pictures -----------------------------------------------------------------------------
    def set_camera(self, camera, size):
        SC = self.model.SC
        w, h = size
        SC.visualizationSettings.view0.window.renderWindowSize = [int(w), int(h)]
        if not self._view_initialised:   # the first call initialises the render state
            SC.renderer.ZoomAll()
            SC.renderer.RedrawAndGetImage(useRaytracer=True)
            self._view_initialised = True
        apply_camera(SC.renderer, camera, size)

    def image(self, camera="side", size=(800, 600), label=""):
        """Raytraced RGB image (h, w, 3) uint8 of the current visualization state, annotated."""
        parse_cameras([camera])
        self.set_camera(camera, size)
        img = np.array(self.model.SC.renderer.RedrawAndGetImage(useRaytracer=True), dtype=np.uint8)
        if label:
            img = annotate(img, label)
        return img

    def render(self, q, qt, t, camera="side", size=(800, 600), magnification=1.0, file=None, note=""):
        """Picture of state (q, qt) at time t, magnified about equilibrium; `note`: an extra line."""
        self.set_state(q, qt, t, magnification)
        img = self.image(camera, size, self.label(t, camera, magnification, note))
        if file is not None:
            save_png(img, file)
        return img

    def label(self, t, camera, magnification=1.0, note=""):
        """The text printed on a picture: magnification, time, case, camera, the arrows' scale."""
        return (f"displacement magnification x{magnification:g}   t = {t:.3f} s\n"
                f"{self.model.speed_kmh:g} km/h, {self.model.load_t:g} t, {self.model.rig}   [{camera}]"
                + (f"\narrows: contact normal forces at the true state, 0.4 m = 50 kN; "
                   f"{self.static_forces_text}" if self.arrows else "")
                + (f"\n{note}" if note else ""))

    def graphics_triangles(self):
        """Triangles (n, 3, 3) and their colours (n, 4) of the current visualization state."""
        gd = self.model.SC.renderer.GetGraphicsData(flatShapes=True)
        tri = np.asarray(gd["triangles"]["points"], dtype=float).reshape(-1, 3, 3)
        col = np.asarray(gd["triangles"]["colors"], dtype=float).reshape(-1, 3, 4)[:, 0, :]
        return tri, col


def annotate(img, text):
    from PIL import Image, ImageDraw
    im = Image.fromarray(img)
    d = ImageDraw.Draw(im)
    lines = text.split("\n")
    d.rectangle([0, 0, im.width, 4 + 13 * len(lines)], fill=(255, 255, 255))
    for k, line in enumerate(lines):
        d.text((4, 2 + 13 * k), line, fill=(0, 0, 0))
    return np.asarray(im)


def save_png(img, file):
    from PIL import Image
    safe_write.make_output_dir(Path(file).parent)
    safe_write.write_with(file, lambda fh: Image.fromarray(np.asarray(img, dtype=np.uint8)).save(fh, format="PNG"))


def png_bytes(img):
    """The PNG file `save_png` writes for img, as bytes."""
    import io
    from PIL import Image
    buf = io.BytesIO()
    Image.fromarray(np.asarray(img, dtype=np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def save_gif(images, file, fps):
    from PIL import Image
    frames = [Image.fromarray(np.asarray(i, dtype=np.uint8)).convert("P", palette=Image.ADAPTIVE)
              for i in images]
    safe_write.write_with(file, lambda fh: frames[0].save(
        fh, format="GIF", save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)),
        loop=0))


def mp4_writer_available():
    """None if MP4 can be written, else the one-line reason (imageio-ffmpeg is an optional extra)."""
    try:
        import imageio_ffmpeg
        imageio_ffmpeg.get_ffmpeg_exe()
    except Exception as err:  # ImportError, or the package without its ffmpeg binary
        return (f"MP4 not written: imageio-ffmpeg is not available ({type(err).__name__}); "
                f"pip install -e \".[video]\" adds it (the GIF is written)")
    return None


def save_mp4(images, file, fps):
    """H.264 MP4 (yuv420p, plays everywhere) of RGB images; odd sizes are padded by one pixel."""
    import imageio_ffmpeg
    h, w = np.asarray(images[0]).shape[:2]
    W, H = w + w % 2, h + h % 2

    def fill(tmp):   # ffmpeg writes by name: the temporary file of safe_write, format named
        writer = imageio_ffmpeg.write_frames(str(tmp), (W, H), fps=float(fps), codec="libx264",
                                             pix_fmt_out="yuv420p", macro_block_size=1, quality=7,
                                             output_params=["-f", "mp4"])
        writer.send(None)
        for im in images:
            im = np.asarray(im, dtype=np.uint8)[..., :3]
            if (W, H) != (w, h):
                im = np.pad(im, ((0, H - h), (0, W - w), (0, 0)), mode="edge")
            writer.send(np.ascontiguousarray(im))
        writer.close()
    return safe_write.write_with(file, fill, by_name=True)


class Progress:
    """One line per step on stderr: frames done / total, elapsed and estimated time left."""

    def __init__(self, total, quiet=False, every_s=2.0):
        self.total, self.quiet, self.every_s = int(total), quiet, every_s
        self.t0 = time.perf_counter()
        self.last = -1e9
        self.done = 0

    def step(self, what=""):
        self.done += 1
        now = time.perf_counter()
        if self.quiet or (now - self.last < self.every_s and self.done not in (1, self.total)):
            return
        self.last = now
        el = now - self.t0
        left = el / self.done * (self.total - self.done)
        print(f"  render: frame {self.done}/{self.total} ({100 * self.done / self.total:.0f} %)"
              f"{'  ' + what if what else ''}, {el:.1f} s elapsed, about {left:.0f} s left",
              file=sys.stderr, flush=True)


# ----------------------------------------------------------------------------------------------
def write_stl(triangles, file, name="boglab_bogie", binary=True):
    """STL of triangles (n, 3, 3) with their unit normals; returns the number of facets.

    binary (the default): the binary STL format (80-byte header, facet count, per facet the
    normal and three vertices as little-endian float32 and a zero attribute word), read by every
    STL viewer and about 5 times smaller and 20 times faster to write than ASCII; binary=False:
    ASCII STL ("solid NAME" ... "endsolid NAME", 6 significant digits)."""
    tri = np.asarray(triangles, dtype=float)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(ln > 0, n / np.where(ln > 0, ln, 1), 0.0)
    safe_write.make_output_dir(Path(file).parent)
    if binary:
        safe_write.write_output(file, stl_bytes(tri, name))
        return len(tri)
    lines = [f"solid {name}"]
    for nn, t in zip(n, tri):
        lines.append(f"facet normal {nn[0]:.6e} {nn[1]:.6e} {nn[2]:.6e}\n outer loop")
        lines += [f"  vertex {v[0]:.6e} {v[1]:.6e} {v[2]:.6e}" for v in t]
        lines.append(" endloop\nendfacet")
    lines.append(f"endsolid {name}")
    safe_write.write_output(file, "\n".join(lines) + "\n")
    return len(tri)


# one facet of a binary STL file (50 bytes)
STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


def stl_bytes(triangles, name="boglab_bogie"):
    """The binary STL file of triangles (n, 3, 3) (see `write_stl`), as bytes."""
    tri = np.asarray(triangles, dtype=float)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(ln > 0, n / np.where(ln > 0, ln, 1), 0.0)
    rec = np.zeros(len(tri), dtype=STL_RECORD)
    rec["normal"], rec["vertices"] = n, tri
    header = f"binary STL {name}".encode("ascii", "replace")[:80].ljust(80, b" ")
    return header + np.uint32(len(tri)).astype("<u4").tobytes() + rec.tobytes()


def read_stl(file):
    """Triangles (n, 3, 3) and normals (n, 3) of a binary STL file (as written by `write_stl`)."""
    data = Path(file).read_bytes()
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    if len(data) != 84 + count * STL_RECORD.itemsize:
        raise ValueError(f"{file}: not a binary STL file of {count} facets ({len(data)} bytes)")
    rec = np.frombuffer(data, STL_RECORD, count, 84)
    return rec["vertices"].astype(float), rec["normal"].astype(float)


def write_vtk(triangles, colors, file, title="boglab bogie"):
    """Legacy VTK polydata (ParaView, Blender importers) with per-triangle RGB colours."""
    tri = np.asarray(triangles, dtype=float).reshape(-1, 3)
    n = len(tri) // 3
    out = ["# vtk DataFile Version 3.0", title, "ASCII", "DATASET POLYDATA", f"POINTS {3 * n} float"]
    out += [f"{p[0]:.6g} {p[1]:.6g} {p[2]:.6g}" for p in tri]
    out.append(f"POLYGONS {n} {4 * n}")
    out += [f"3 {3 * i} {3 * i + 1} {3 * i + 2}" for i in range(n)]
    out += [f"CELL_DATA {n}", "COLOR_SCALARS rgb 3"]
    out += [f"{c[0]:.3f} {c[1]:.3f} {c[2]:.3f}" for c in colors]
    safe_write.write_output(file, "\n".join(out) + "\n")


def export_stl(scene, file, magnification=1.0):
    """STL of the scene at its current (static unless set otherwise) state; returns the facet count."""
    tri, _ = scene.graphics_triangles()
    if len(tri) == 0:
        raise RuntimeError("the scene has no triangles to export")
    return write_stl(tri, file)


# ----------------------------------------------------------------------------------------------
def write_solution_file(file, t, q, qt=None, writer="scenarios.render"):
    """Exudyn text solution file (readable by exudyn.utilities.LoadSolutionFile) of t, q (, qt).

    `writer` (the command that wrote it) goes into the header line."""
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    n = q.shape[1]
    cols = [q] if qt is None else [q, np.asarray(qt, dtype=float)]
    nv = 0 if qt is None else n
    data = np.column_stack([t] + cols)
    header = ["#Exudyn generic solver solution file",
              f"#simulation started={time.strftime('%Y-%m-%d %H:%M:%S')} (written by {writer})",
              "#columns contain: time, ODE2 displacements" + (", ODE2 velocities" if nv else ""),
              f"#number of system coordinates [nODE2, nODE1, nAlgebraic, nData] = [{n},0,0,0]",
              f"#number of written coordinates [nODE2, nVel2, nAcc2, nODE1, nVel1, nAlgebraic, nData] = "
              f"[{n},{nv},0,0,0,0,0]",
              f"#total columns exported  (excl. time) = {n + nv}",
              f"#number of time steps (planned) = {len(t)}", "#"]
    safe_write.make_output_dir(Path(file).parent)
    with safe_write.open_output(file) as f:
        f.write("\n".join(header) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.12g")
    return Path(file)


def solution_from_timeseries(folder, rate=200.0, writer="scenarios.render"):
    """Write RUN_FOLDER/solution.txt from timeseries.npz, decimated to about `rate` Hz."""
    folder = Path(folder)
    ts = load_timeseries(folder)
    t = ts["t"]
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    step = max(1, int(round(1.0 / (rate * dt))))
    return write_solution_file(folder / SOLUTION_FILE, t[::step], ts["q"][::step], ts["qt"][::step],
                               writer=writer)


def load_timeseries(folder, run_option=True):
    """t, q, qt of a run folder. run_option: the message may suggest --run (scenarios.render has
    it, scenarios.view has not)."""
    f = Path(folder) / "timeseries.npz"
    if not f.is_file():
        raise FileNotFoundError(f"{f} not found: RUN_FOLDER must hold the timeseries.npz of a scenario "
                                f"run (python -m scenarios.nominal --out RUN_FOLDER)"
                                + (", or use --run" if run_option else ""))
    d = np.load(f)
    q = d["q"]
    if q.ndim != 2 or q.shape[1] != 21:
        raise ValueError(f"{f}: q must have 21 columns, has shape {q.shape}")
    qt = d["qt"] if "qt" in d.files else np.gradient(q, d["t"], axis=0)
    return {"t": d["t"], "q": q, "qt": qt}


def model_for_folder(folder):
    """Rebuild the model of a run from its summary.json; returns (model, q_static)."""
    from model.bogie import BogieModel, STATE_NAMES
    from model.parameters import load_parameters
    f = Path(folder) / "summary.json"
    try:   # every problem of the file is a ValueError naming it
        s = json.loads(f.read_text(encoding="utf-8")) if f.is_file() else {}
        if not isinstance(s, dict):
            raise ValueError("expected a JSON object (written by scenarios.nominal)")
        params = s.get("parameters")
        p = load_parameters(params if isinstance(params, str) and Path(params).is_file() else None)
        model = BogieModel(p, speed_kmh=s.get("speed_kmh", 50.0), load_t=s.get("load_t", 10.0),
                           rig=s.get("rig", "two-roller"))
        if "static_state" in s:
            q_static = np.array([float(s["static_state"][n]) for n in STATE_NAMES])
            model.q_static = q_static
        else:
            q_static = model.static_equilibrium()
    except KeyError as err:
        raise ValueError(f"{f}: static_state lacks the coordinate {err}") from None
    except (ValueError, TypeError, UnicodeDecodeError, OSError) as err:
        raise ValueError(f"{f}: {err}") from None
    return model, q_static


def static_snapshot(scene, outdir, cameras=("side", "front", "iso"), size=(800, 600), stl=True):
    """Pictures (one raytrace per camera) and the binary STL of the model at its static
    equilibrium, magnification 1, written into outdir (static_CAMERA.png, scene.stl); returns
    their paths."""
    outdir = safe_write.make_output_dir(outdir)
    files = []
    for name, data in static_snapshot_files(scene, cameras, size, stl).items():
        safe_write.write_output(outdir / name, data)
        files.append(outdir / name)
    return files


def static_snapshot_files(scene, cameras=("side", "front", "iso"), size=(800, 600), stl=True):
    """The files of `static_snapshot` in memory: {file name: bytes}, in writing order (the state
    and its contact forces are set once)."""
    out = {}
    scene.set_state(scene.q_static, np.zeros_like(scene.q_static), 0.0)
    for cam in cameras:
        out[f"static_{cam}.png"] = png_bytes(scene.image(cam, size, scene.label(0.0, cam)))
    if stl:
        tri, _ = scene.graphics_triangles()
        if len(tri) == 0:
            raise RuntimeError("the scene has no triangles to export")
        out["scene.stl"] = stl_bytes(tri)
    return out


def start_note(scene, q0, magnification):
    """Why the first frame looks odd: the run starts from a perturbed equilibrium, magnified."""
    from model.bogie import STATE_NAMES
    dev = scene.deviation_note(q0, magnification)
    if not dev:
        return ""
    dq = np.asarray(q0, dtype=float) - scene.q_static
    ang = [(abs(v), n) for n, v in zip(STATE_NAMES, dq) if n.startswith(("phi", "psi", "theta"))]
    amax, name = max(ang)
    text = (f"start: equilibrium plus the initial perturbation {dev}: not an equilibrium, so the "
            f"forces\ndiffer from the static ones")
    big = math.degrees(magnification * amax)
    if big > 2.0:
        text += (f"; x{magnification:g} turns {name} {amax * 1e3:.2g} mrad into {big:.1f} deg "
                 f"(a yawed wheelset shows its far wheel beside the near one)")
    return text
