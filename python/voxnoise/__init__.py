"""VoxNoise from Python: noise at NumPy points, noise on grids, and cloud scenes into .vdb sequences.

A thin layer over the C++ library (the extension ``voxnoise._voxnoise``); the library does the work:

    import numpy, voxnoise
    pts = numpy.random.default_rng(1).uniform(-4, 4, (1_000_000, 3))
    v = voxnoise.sample(pts, noise="modified", hash="pcg")          # (N,) float64, as `voxnoise sample`
    g = voxnoise.grid((0, 0, 0), 0.05, (64, 64, 64), fractal="fbm")  # (64, 64, 64) float32
    voxnoise.cloud(voxnoise.Scene("examples/stratus.json"), "out/stratus", frames=(1, 3))

The noise options are those of ``voxnoise sample``, checked by the same library code, so the
defaults and the checks are the command line's; an option left at None is not given (the command
line's default applies).  Bad input raises ValueError (TypeError for a wrong type) with the
command line's message, naming the keyword (``table_res``) where the command line names its
option (``--table-res``); a scene error is a SceneError (a ValueError) that also
carries the JSON path and the line.
"""
import json as _json
import math as _math
import numbers as _numbers
import os as _os

import numpy as _np

from . import _voxnoise as _core

__version__ = _core.__version__
__all__ = ["sample", "grid", "Scene", "SceneError", "cloud", "read_grid", "info", "info_text", "batch_target",
           "noise_names"]

batch_target = _core.batch_target
noise_names = _core.noise_names
HAVE_VOLUMES = _core.HAVE_VOLUMES


def _number(x, what):
    if isinstance(x, bool) or not isinstance(x, _numbers.Real):
        raise TypeError("%s: expected a number, got %r" % (what, x))
    return float(x)


def _noise_args(noise, hash, mode, table_res, precision, period, frequency, fractal, octaves, lacunarity, gain,
                footprint):
    """The options given (not None) as the keywords the library checks (noise/options.h)."""
    args = {}
    for key, value in (("noise", noise), ("hash", hash), ("mode", mode), ("precision", precision),
                       ("fractal", fractal)):
        if value is not None:
            if not isinstance(value, str):
                raise TypeError("%s: expected a name (a string), got %r" % (key, value))
            args[key] = value
    if table_res is not None:
        if isinstance(table_res, bool) or not isinstance(table_res, _numbers.Integral):
            raise TypeError("table_res: expected an integer, got %r" % (table_res,))
        args["table_res"] = int(table_res)
    if period is not None:
        items = [period] if isinstance(period, _numbers.Number) else list(period)
        args["period"] = [_number(k, "period") for k in items]
    for key, value in (("frequency", frequency), ("octaves", octaves), ("lacunarity", lacunarity), ("gain", gain),
                       ("footprint", footprint)):
        if value is not None:
            args[key] = _number(value, key)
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
    info_text = _core.info_text

    def info(path):
        """A .vdb file's facts as a dict (what ``voxnoise info`` prints; ``info_text`` gives that text):
        file, file_bytes, file_version, metadata (the file's, e.g. voxnoise_scene, voxnoise_frame), and
        grids, one dict each: name, type ("float", "vec3s"), class, half, voxel_size, active_voxels,
        memory_bytes, index_bbox and world_bbox (None when empty), value_range (float grids), background,
        metadata.  Raises ValueError naming the file when it is missing or damaged.
        """
        return _json.loads(_core._info_json(_os.fspath(path)))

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
            return tuple(_core._parse_frames(frames))  # the syntax of --frames: A-B, A..B, A:B or one frame A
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
        /animation/frames), one frame, (first, last) or "A-B"; frames are 0 to 1000000.  threads: 0 =
        all cores (the voxels are the same for any count).  progress: called as progress(done, total,
        frame_info) as each frame's file is complete (or skipped), in order; an exception it raises
        stops the run and propagates: the frame being filled while that frame's file was written may
        still complete, no frame after it is started.  max_memory: bytes per frame (default half the
        RAM), as --max-memory.  Once the first frame is written, a range whose files would not fit
        the folder's free space is refused (ValueError) unless ``force``; the run's warnings (an empty
        frame, a range of 10 GiB or more) are RuntimeWarnings.
        Returns one dict per frame, as progress gets them: frame, file, skipped, done, total, line (what
        ``voxnoise cloud`` prints for it), and for a frame written active_voxels, file_bytes, seconds,
        fill_seconds, write_seconds, time, min, max, octaves and counters (a dict of what
        ``voxnoise cloud --verbose`` prints).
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
