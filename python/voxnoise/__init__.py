"""VoxNoise from Python: noise at NumPy points, noise on grids, and cloud scenes into .vdb sequences.

A thin layer over the C++ library (the extension ``voxnoise._voxnoise``); the library does the work:

    import numpy, voxnoise
    pts = numpy.random.default_rng(1).uniform(-4, 4, (1_000_000, 3))
    v = voxnoise.sample(pts, noise="modified", hash="pcg")          # (N,) float64, as `voxnoise sample`
    g = voxnoise.grid((0, 0, 0), 0.05, (64, 64, 64), fractal="fbm")  # (64, 64, 64) float32
    voxnoise.cloud(voxnoise.Scene("examples/stratus.json"), "out/stratus", frames=(1, 3))

The noise options are those of ``voxnoise sample`` and go through the command line's own parser,
so names, defaults and error messages are the command line's; an option left at None is not
given (the command line's default applies).  Bad input raises ValueError (TypeError for a wrong
type) with the command line's message; a scene error is a SceneError (a ValueError) that also
carries the JSON path and the line.
"""
import json as _json
import math as _math
import numbers as _numbers
import os as _os
import re as _re

import numpy as _np

from . import _voxnoise as _core

__version__ = _core.__version__
__all__ = ["sample", "grid", "Scene", "SceneError", "cloud", "read_grid", "info", "batch_target", "noise_names"]

batch_target = _core.batch_target
noise_names = _core.noise_names
HAVE_VOLUMES = _core.HAVE_VOLUMES


def _text(x):
    # repr of a Python float is the shortest text that reads back as the same double (what
    # CLI11's parser then reads); numpy scalars go through float() first.
    if isinstance(x, bool):
        raise TypeError("expected a number, got %r" % (x,))
    if isinstance(x, _numbers.Integral):
        return str(int(x))
    if isinstance(x, _numbers.Real):
        return repr(float(x))
    raise TypeError("expected a number, got %r" % (x,))


def _noise_args(noise, hash, mode, table_res, precision, period, frequency, fractal, octaves, lacunarity, gain,
                footprint):
    """The argument list `voxnoise sample` would get for these options (only those given)."""
    args = ["--noise", str(noise)]
    for flag, value in (("--hash", hash), ("--mode", mode), ("--precision", precision), ("--fractal", fractal)):
        if value is not None:
            if not isinstance(value, str):
                raise TypeError("%s: expected a name (a string), got %r" % (flag[2:], value))
            args += [flag, value]
    if table_res is not None:
        if isinstance(table_res, bool) or not isinstance(table_res, _numbers.Integral):
            raise TypeError("table_res: expected an integer, got %r" % (table_res,))
        args += ["--table-res", str(int(table_res))]
    if period is not None:
        items = [period] if isinstance(period, _numbers.Number) else list(period)
        args += ["--period", ",".join(_text(k) for k in items)]
    for flag, value in (("--frequency", frequency), ("--octaves", octaves), ("--lacunarity", lacunarity),
                        ("--gain", gain), ("--footprint", footprint)):
        if value is not None:
            args += [flag, _text(value)]
    return args


def sample(points, noise="modified", hash=None, mode=None, precision=None, fractal=None, *, period=None,
           frequency=None, octaves=None, lacunarity=None, gain=None, footprint=None, table_res=None,
           dtype=_np.float64, gradient=False):
    """Noise at N points: ``points`` an (N, d) array, d = 1..4, float32 or float64, any memory order.

    Returns an (N,) array.  With dtype float64 (the default) the values are those ``voxnoise sample``
    prints for the same points and options, bit for bit (hash None = bbs61, mode None = direct,
    precision None = float, fractal None = none, as the command line).  With dtype float32 they are
    the float values of the library's batch path (noise::evalPoints), which grid() and the cloud
    fills also give.  As the command line, a point with a non-finite coordinate gives 0.  The
    evaluation runs without the GIL.

    With ``gradient=True`` returns ``(values, gradients)``: the same values, and the analytic
    gradient, an array of ``points.shape`` in ``dtype`` whose row i holds d value / d point_a
    (noise::evalPointsGrad; times ``frequency``, since the noise is taken at points * frequency).
    Gradients exist for noise "modified" (modes direct and factored) and "improved", alone or
    under any fractal; other choices raise ValueError saying which to use.
    """
    dt = _np.dtype(dtype)
    if dt not in (_np.float32, _np.float64):
        raise TypeError("dtype: float32 or float64, got %s" % dt)
    if not isinstance(points, _np.ndarray):
        points = _np.asarray(points, dtype=_np.float64)
    args = _noise_args(noise, hash, mode, table_res, precision, period, frequency, fractal, octaves, lacunarity, gain,
                       footprint)
    return _core._sample(points, args, dt == _np.float32, bool(gradient))


def grid(origin, step, shape, noise="modified", hash=None, mode=None, precision=None, fractal=None, *, period=None,
         octaves=None, lacunarity=None, gain=None, footprint=None, table_res=None, first=(0, 0, 0)):
    """Noise on a regular grid through the library's grid path (noise::evalGrid): a float32 array
    of ``shape`` (nx, ny, nz) whose value [i, j, k] is the noise at
    ``origin[a] + (first[a] + idx_a) * step[a]`` (computed in double), with ``origin[3]`` as a fixed
    w for 4D noise: equal to ``sample(points, dtype=numpy.float32)`` at those points.  ``step`` is one
    number or three.  The options are sample()'s (no frequency: scale origin and step instead).
    """
    origin = [float(v) for v in origin]
    step = [float(step)] * 3 if isinstance(step, _numbers.Number) else [float(v) for v in step]
    shape = [_index(v, "shape") for v in shape]
    first = [_index(v, "first") for v in first]
    args = _noise_args(noise, hash, mode, table_res, precision, period, None, fractal, octaves, lacunarity, gain,
                       footprint)
    return _core._grid(origin, step, shape, first, args)


def _index(v, what):
    if isinstance(v, bool) or not isinstance(v, _numbers.Integral):
        raise TypeError("%s: expected integers, got %r" % (what, v))
    return int(v)


if HAVE_VOLUMES:
    SceneError = _core.SceneError
    read_grid = _core.read_grid
    info = _core.info

    class Scene:
        """A cloud scene (docs/SCENES.md): from a file (JSON, comments allowed), a dict, or the default
        animated cumulus (no argument).  Parsed and validated as ``voxnoise cloud`` does: every default
        filled in, and a bad value raises SceneError (a ValueError) with the command line's message
        ("FILE:LINE: /json/path: ..."), and ``.path`` and ``.line``.  A dict is read as its
        ``json.dumps(d, indent=2)`` text, which the line numbers refer to.
        """

        def __init__(self, source=None):
            if source is None:
                self._scene = _core._default_scene()
            elif isinstance(source, Scene):
                self._scene = source._scene
            elif isinstance(source, dict):
                try:
                    text = _json.dumps(source, indent=2, allow_nan=False)
                except ValueError:
                    raise ValueError("scene dict: a number is NaN or infinite; a scene holds finite numbers") from None
                self._scene = _core._parse_scene(text, "scene dict")
            elif isinstance(source, (str, _os.PathLike)):
                path = _os.fspath(source)
                if not _os.path.exists(path):
                    raise FileNotFoundError("scene file not found: " + path)
                self._scene = _core._load_scene_file(path)
            else:
                raise TypeError("Scene: expected a file path, a dict or None, got %s" % type(source).__name__)

        @classmethod
        def from_json(cls, text, source="scene text"):
            """Parse scene JSON text; @a source names it in messages."""
            s = cls.__new__(cls)
            s._scene = _core._parse_scene(text, source)
            return s

        @property
        def json(self):
            """The canonical scene, every default filled in: what ``voxnoise cloud --print-scene`` prints."""
            return self._scene.json

        def to_dict(self):
            """The canonical scene as a dict (every key, as ``--print-scene``)."""
            return _json.loads(self._scene.json)

        @property
        def frame_range(self):
            return (self._scene.frame_start, self._scene.frame_end)

        @property
        def voxel_size(self):
            return self._scene.voxel_size

        @property
        def noise_dims(self):
            return self._scene.noise_dims

        @property
        def domain(self):
            return (tuple(self._scene.domain_min), tuple(self._scene.domain_max))

        def frame_file(self, frame):
            """The file name of a frame (outputs/path with the frame number), relative to the output folder."""
            return _core._frame_path(self._scene.path, int(frame))

        def __eq__(self, other):
            return isinstance(other, Scene) and self.json == other.json

        def __repr__(self):
            return "voxnoise.Scene(frames %d-%d, voxel %g, %dD noise)" % (
                self._scene.frame_start, self._scene.frame_end, self._scene.voxel_size, self._scene.noise_dims)

    def _frames(frames, scene):
        if frames is None:
            return scene.frame_range
        if isinstance(frames, str):
            # The syntax of --frames (cmd_cloud.cpp): A-B, A..B, A:B or one frame A.
            m = _re.match(r"^\s*(-?[0-9]+)\s*(?:(?:-|\.\.|:)\s*(-?[0-9]+))?\s*$", frames)
            if not m:
                raise ValueError("frames: '%s' is not a frame range; use A-B (e.g. 1-48) or one frame number" % frames)
            a = int(m.group(1))
            return (a, int(m.group(2)) if m.group(2) is not None else a)
        if isinstance(frames, _numbers.Integral) and not isinstance(frames, bool):
            return (int(frames), int(frames))
        a, b = frames
        return (_index(a, "frames"), _index(b, "frames"))

    def cloud(scene=None, out_dir="out", frames=None, threads=0, force=False, progress=None, max_memory=None):
        """Write the frames of a scene into ``out_dir`` as ``voxnoise cloud SCENE -o OUT_DIR`` does: the
        same files (the same voxels; the bytes too but the header's random UUID), each written
        atomically; frames already complete for this scene are skipped unless ``force``; a folder
        holding another scene's frames under these names is refused (ValueError) unless ``force``.

        scene: a Scene, a path, a dict or None (the default cumulus).  frames: None (the scene's
        /animation/frames), one frame, (first, last) or "A-B".  threads: 0 = all cores (the voxels are
        the same for any count).  progress: called as progress(done, total, frame_info) after each
        frame; an exception it raises stops the run after that frame and propagates.
        max_memory: bytes per frame (default half the RAM), as --max-memory.
        Returns one dict per frame (frame, file, skipped, active_voxels, min, max, ...).
        """
        if not isinstance(scene, Scene):
            scene = Scene(scene)
        first, last = _frames(frames, scene)
        if max_memory is not None and (not isinstance(max_memory, _numbers.Integral) or max_memory < 1):
            raise ValueError("max_memory: a number of bytes >= 1, got %r" % (max_memory,))
        if isinstance(threads, bool) or not isinstance(threads, _numbers.Integral):
            raise TypeError("threads: expected an integer, got %r" % (threads,))
        return _core._cloud(scene._scene, _os.fspath(out_dir), first, last, int(threads), bool(force),
                            int(max_memory or 0), progress)
