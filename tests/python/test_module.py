"""The voxnoise Python module (python/) against the real command line.

Run by ctest (label python) with PYTHONPATH=build/python, VOXNOISE_EXE (the `voxnoise` executable)
and VOXNOISE_TEST_WORK (a scratch folder).  What it holds the module to:
  - sample() gives `voxnoise sample`'s values bit for bit (every variant, modes, precisions,
    fractals, periods, frequency, 1D-4D, float32/float64 in C and F order, NaN and inf points);
  - grid() equals sample() at the grid's points (float32: the batch values);
  - every option error is the command line's message, as ValueError; wrong shapes, dtypes, empty
    arrays and unknown names raise, nothing crashes;
  - Scene parses files and dicts as `voxnoise cloud` does (--print-scene's canonical JSON, the
    SceneError path and line), and cloud() writes the frames `voxnoise cloud` writes: the same
    voxels, and the same bytes but the header's random UUID.
"""
import json
import os
import re
import shutil
import subprocess
import threading

import numpy as np
import pytest

import voxnoise

EXE = os.environ.get("VOXNOISE_EXE", "voxnoise")
SRC = os.environ.get("VOXNOISE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
WORK = os.environ.get("VOXNOISE_TEST_WORK", "/tmp/voxnoise_python_test")


def cli_sample(points, args):
    """Values `voxnoise sample ARGS` prints for these points (written with repr: exact doubles)."""
    text = "".join(" ".join(repr(float(c)) for c in p) + "\n" for p in points)
    r = subprocess.run([EXE, "sample"] + args, input=text, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return np.array([float(v) for v in r.stdout.split()], dtype=np.float64)


def cli_error(args, text="0 0 0\n"):
    r = subprocess.run([EXE, "sample"] + args, input=text, capture_output=True, text=True)
    assert r.returncode == 2, (args, r.stdout, r.stderr)
    prefix = "voxnoise sample: "
    assert r.stderr.startswith(prefix), r.stderr
    return r.stderr[len(prefix):].strip()


def kwargs_of(args):
    """The sample() keywords for a command-line option list."""
    kw = {}
    it = iter(args)
    for flag in it:
        value = next(it)
        key = flag[2:].replace("-", "_")
        if key in ("octaves", "lacunarity", "gain", "footprint", "frequency"):
            value = float(value)
        elif key == "table_res":
            value = int(value)
        elif key == "period":
            value = [int(v) for v in value.split(",")]
        kw[key] = value
    return kw


def rng_points(n, d, seed=7, scale=20.0):
    return np.random.default_rng(seed).uniform(-scale, scale, (n, d))


# ---- sample: bit for bit with `voxnoise sample` --------------------------------------------

CASES = [
    (3, ["--noise", "modified"]),
    (3, ["--noise", "modified", "--hash", "pcg", "--precision", "double"]),
    (4, ["--noise", "modified", "--hash", "perm289"]),
    (1, ["--noise", "modified"]),
    (2, ["--noise", "modified", "--mode", "table", "--table-res", "8"]),
    (3, ["--noise", "modified", "--mode", "factored"]),
    (4, ["--noise", "modified", "--mode", "factored", "--precision", "double"]),
    (3, ["--noise", "perlin1985"]),
    (3, ["--noise", "improved"]),
    (4, ["--noise", "improved", "--precision", "double"]),
    (2, ["--noise", "value-linear", "--hash", "pcg"]),
    (3, ["--noise", "value-cubic", "--period", "4,5,6"]),
    (3, ["--noise", "modified", "--fractal", "fbm", "--octaves", "5.5", "--gain", "0.6"]),
    (4, ["--noise", "modified", "--fractal", "turbulence", "--lacunarity", "2", "--period", "0,0,0,12"]),
    (3, ["--noise", "modified", "--fractal", "ridged", "--footprint", "0.01", "--frequency", "0.37"]),
    (3, ["--noise", "modified", "--frequency", "2.5"]),
]


@pytest.mark.parametrize("dims,args", CASES, ids=[" ".join(a[1:]) for _, a in CASES])
def test_sample_is_the_command_lines_bit_for_bit(dims, args):
    pts = rng_points(300, dims)
    pts[:3] = 0.0  # lattice points
    got = voxnoise.sample(pts, **kwargs_of(args))
    want = cli_sample(pts, args)
    assert got.dtype == np.float64 and got.shape == (len(pts),)
    np.testing.assert_array_equal(got.view(np.uint64), want.view(np.uint64))
    assert np.any(got != 0)


def test_sample_accepts_float32_and_any_memory_order():
    pts64 = rng_points(500, 3, seed=3)
    pts32 = pts64.astype(np.float32)
    base = voxnoise.sample(pts32.astype(np.float64), hash="pcg")
    for variant in (pts32, np.asfortranarray(pts32), np.asfortranarray(pts32.astype(np.float64)),
                    np.ascontiguousarray(np.repeat(pts32.astype(np.float64), 2, axis=0)[::2])):
        np.testing.assert_array_equal(voxnoise.sample(variant, hash="pcg"), base)
    # a strided view (every other column of a wider array)
    wide = np.zeros((500, 6))
    wide[:, ::2] = pts64
    np.testing.assert_array_equal(voxnoise.sample(wide[:, ::2], hash="pcg"), voxnoise.sample(pts64, hash="pcg"))
    np.testing.assert_array_equal(cli_sample(pts32, ["--noise", "modified", "--hash", "pcg"]), base)
    # an unaligned float64 array (a view 1 byte into a buffer)
    raw = np.zeros(500 * 3 * 8 + 1, dtype=np.uint8)
    unaligned = raw[1:].view(np.float64).reshape(500, 3)
    unaligned[:] = pts64
    assert not unaligned.flags.aligned
    np.testing.assert_array_equal(voxnoise.sample(unaligned, hash="pcg"), voxnoise.sample(pts64, hash="pcg"))
    # a list of lists is read as float64
    np.testing.assert_array_equal(voxnoise.sample(pts64[:4].tolist()), voxnoise.sample(pts64[:4]))


def test_sample_float32_is_the_batch_path_and_the_rounded_fractal():
    pts = rng_points(400, 3, seed=11)
    args = dict(fractal="fbm", octaves=4.0)
    f32 = voxnoise.sample(pts, dtype=np.float32, **args)
    f64 = voxnoise.sample(pts, **args)
    assert f32.dtype == np.float32
    np.testing.assert_array_equal(f32, f64.astype(np.float32))
    assert np.any(f64 != f32.astype(np.float64))  # the fractal sums in double: not all floats


def test_non_finite_points_give_zero_as_the_command_line():
    pts = np.array([[np.nan, 0.5, 0.5], [0.5, np.inf, 0.5], [0.5, 0.5, -np.inf], [0.3, 1.7, -2.2]])
    got = voxnoise.sample(pts, hash="pcg", precision="double")
    assert list(got[:3]) == [0.0, 0.0, 0.0] and got[3] != 0
    r = subprocess.run([EXE, "sample", "--noise", "modified", "--hash", "pcg", "--precision", "double"],
                       input="nan 0.5 0.5\n0.5 inf 0.5\n0.5 0.5 -inf\n0.3 1.7 -2.2\n", capture_output=True, text=True)
    np.testing.assert_array_equal(got, [float(v) for v in r.stdout.split()])
    assert voxnoise.sample(pts, hash="pcg", precision="double")[3] == pytest.approx(0.18683778150133784, abs=0)


def test_empty_points_give_an_empty_result():
    for d in (1, 3, 4):
        out = voxnoise.sample(np.zeros((0, d)))
        assert out.shape == (0,) and out.dtype == np.float64


@pytest.mark.parametrize("args", [
    ["--noise", "modifed"],
    ["--noise", "modified", "--hash", "sha"],
    ["--noise", "perlin1985", "--hash", "pcg"],
    ["--noise", "modified", "--mode", "warp"],
    ["--noise", "modified", "--table-res", "8"],
    ["--noise", "modified", "--precision", "half"],
    ["--noise", "modified", "--frequency", "nan"],
    ["--noise", "modified", "--frequency", "-1"],
    ["--noise", "modified", "--fractal", "fbm", "--octaves", "nan"],
    ["--noise", "modified", "--fractal", "fbm", "--gain", "9"],
    ["--noise", "modified", "--octaves", "3"],
    ["--noise", "modified", "--fractal", "swirl"],
    ["--noise", "perlin1985", "--period", "4,4,4"],
    ["--noise", "modified", "--mode", "table", "--hash", "pcg"],
    ["--noise", "modified", "--mode", "factored"],  # 3D, 4D only: the points' dimension decides
    ["--noise", "perlin1985", "--mode", "table"],
])
def test_bad_options_raise_the_command_lines_message(args):
    message = cli_error(args, text="0.5 0.25\n")
    with pytest.raises(ValueError) as e:
        voxnoise.sample(np.array([[0.5, 0.25]]), **kwargs_of(args))
    # The command line names the input line that set the dimension; the module names the array;
    # where the command line names an option (--table-res), the module names the keyword (table_res).
    got = str(e.value).replace("points: 2 coordinates per point", "line 1: 2 numbers")
    assert python_names(got) == python_names(message)
    for flag in args[::2]:
        if flag != "--noise" and flag + " " in message:
            assert flag[2:].replace("-", "_") in got, (flag, got)


def python_names(text):
    return re.sub(r"--([a-z][a-z-]*)", lambda m: m.group(1).replace("-", "_"), text)


def test_option_messages_name_the_keywords():
    with pytest.raises(ValueError, match=r"^table_res applies to mode table only$"):
        voxnoise.sample(np.zeros((2, 3)), table_res=8)
    with pytest.raises(ValueError, match=r"^octaves needs fractal fbm\|turbulence\|ridged$"):
        voxnoise.sample(np.zeros((2, 3)), octaves=3)
    with pytest.raises(ValueError, match="takes no hash"):
        voxnoise.sample(np.zeros((2, 3)), noise="perlin1985", hash="pcg")
    with pytest.raises(TypeError, match="period"):
        voxnoise.sample(np.zeros((2, 3)), period=["a"])


def test_wrong_shapes_dtypes_and_names_raise():
    with pytest.raises(ValueError, match=r"expected an \(N, d\) array.*shape \(5,\)"):
        voxnoise.sample(np.zeros(5))
    with pytest.raises(ValueError, match=r"shape \(2, 3, 1\)"):
        voxnoise.sample(np.zeros((2, 3, 1)))
    with pytest.raises(ValueError, match="5 coordinates per point.*1 to 4"):
        voxnoise.sample(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="0 coordinates per point"):
        voxnoise.sample(np.zeros((3, 0)))
    with pytest.raises(ValueError):
        voxnoise.sample(np.float64(3.0))
    for dt in (np.int32, np.int64, np.complex128, np.float16, object, bool):
        with pytest.raises(TypeError, match="float32 or float64"):
            voxnoise.sample(np.zeros((2, 3), dtype=dt))
    with pytest.raises(TypeError):
        voxnoise.sample(np.zeros((2, 3)), dtype=np.int32)
    with pytest.raises(TypeError):
        voxnoise.sample(np.zeros((2, 3)), hash=3)
    with pytest.raises(TypeError):
        voxnoise.sample(np.zeros((2, 3)), colour="red")
    with pytest.raises(ValueError, match="unknown noise 'simplex'"):
        voxnoise.sample(np.zeros((2, 3)), noise="simplex")
    with pytest.raises(ValueError):
        voxnoise.sample([["a", "b", "c"]])
    with pytest.raises(ValueError, match="--mode factored"):
        voxnoise.sample(np.zeros((2, 3)), mode="table", gradient=True)
    with pytest.raises(ValueError, match="no analytic gradient"):
        voxnoise.sample(np.zeros((2, 3)), noise="value-cubic", fractal="fbm", gradient=True)


GRADIENT_CASES = [
    (1, ["--noise", "improved"]),
    (2, ["--precision", "double"]),
    (3, []),
    (3, ["--mode", "factored", "--hash", "pcg"]),
    (3, ["--fractal", "fbm", "--octaves", "6"]),
    (3, ["--noise", "improved", "--fractal", "ridged", "--octaves", "4", "--precision", "double"]),
    (4, ["--fractal", "turbulence", "--octaves", "3", "--frequency", "0.7"]),
    (4, ["--hash", "perm289", "--period", "8,8,8,8", "--precision", "double"]),
]


@pytest.mark.parametrize("dims,args", GRADIENT_CASES)
def test_sample_gradient_keeps_the_values_and_has_the_points_shape(dims, args):
    pts = rng_points(1000, dims, seed=17)
    for dt in (np.float64, np.float32):
        want = voxnoise.sample(pts, dtype=dt, **kwargs_of(args))
        values, grads = voxnoise.sample(pts, dtype=dt, gradient=True, **kwargs_of(args))
        assert values.tobytes() == want.tobytes()  # the same values, bit for bit
        assert grads.shape == pts.shape and grads.dtype == dt
        assert np.all(np.isfinite(grads)) and np.abs(grads).max() > 0.1


@pytest.mark.parametrize("dims,args", [c for c in GRADIENT_CASES if "double" in c[1] and "ridged" not in c[1]] +
                         [(3, ["--precision", "double", "--fractal", "fbm", "--octaves", "4", "--frequency", "1.5"])])
def test_sample_gradient_matches_central_differences(dims, args):
    """Double precision, smooth cases (the kinks of turbulence and ridged are tests/noise's):
    within tests/noise/test_derivative.cpp's bound h^2 M3 / 6 + delta / h, with M3 = 400 f^3 per
    unit weight (f the octave's frequency, --frequency folded in; the weights 0.5^i taken
    unnormalised, which only widens it), delta = 8.5 * 2^-52 (|q| + 4) + 3e-14 per octave for the
    rounding of the octave coordinate q and of the noise, and h = 2^-14."""
    pts = rng_points(300, dims, seed=23)
    kw = kwargs_of(args)
    _, grads = voxnoise.sample(pts, gradient=True, **kw)
    h = 2.0 ** -14
    freq = float(kw.get("frequency", 1.0))
    octaves = int(kw.get("octaves", 1))
    m3 = sum(0.5 ** i * (freq * 2.0 ** i) ** 3 for i in range(octaves)) * 400
    delta = octaves * (8.5 * 2.0 ** -52 * (20 * freq * 2.0 ** (octaves - 1) + 4) + 3e-14)
    bound = h * h * m3 / 6 + delta / h
    for a in range(dims):
        step = np.zeros(dims)
        step[a] = h
        cd = (voxnoise.sample(pts + step, **kw) - voxnoise.sample(pts - step, **kw)) / (2 * h)
        assert np.abs(cd - grads[:, a]).max() <= bound, (a, np.abs(cd - grads[:, a]).max(), bound)


def test_sample_gradient_folds_in_the_frequency():
    """sample(p, frequency=f) is the noise at p * f, so its gradient is f times the gradient there."""
    pts = rng_points(500, 3, seed=29)
    _, g1 = voxnoise.sample(pts * 2.5, precision="double", fractal="fbm", gradient=True)
    _, g2 = voxnoise.sample(pts, precision="double", fractal="fbm", frequency=2.5, gradient=True)
    np.testing.assert_allclose(g2, 2.5 * g1, rtol=1e-15, atol=0)


def test_sample_releases_the_gil():
    """Two threads evaluating at once finish with the same values as one after the other."""
    pts = rng_points(200_000, 3, seed=5)
    want = voxnoise.sample(pts, fractal="fbm")
    results = [None, None]

    def work(i):
        results[i] = voxnoise.sample(pts, fractal="fbm")

    ts = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for r in results:
        np.testing.assert_array_equal(r, want)


# ---- grid -----------------------------------------------------------------------------------

@pytest.mark.parametrize("kw", [dict(), dict(hash="pcg", fractal="fbm", octaves=5.0),
                                dict(fractal="turbulence", precision="double"), dict(mode="table")])
def test_grid_is_sample_at_the_grid_points(kw):
    origin, step, shape, first = (-1.25, 0.5, 2.0), (0.07, 0.11, 0.05), (5, 6, 7), (3, -2, 1)
    g = voxnoise.grid(origin, step, shape, first=first, **kw)
    assert g.shape == shape and g.dtype == np.float32
    i, j, k = np.meshgrid(*[np.arange(n) for n in shape], indexing="ij")
    pts = np.stack([origin[a] + (first[a] + idx).astype(np.float64) * step[a]
                    for a, idx in enumerate((i, j, k))], axis=-1).reshape(-1, 3)
    np.testing.assert_array_equal(g.reshape(-1), voxnoise.sample(pts, dtype=np.float32, **kw))
    assert np.unique(g).size > 100


def test_grid_4d_has_a_fixed_w():
    g = voxnoise.grid((0.1, 0.2, 0.3, 4.5), 0.25, (4, 3, 2), hash="pcg")
    i, j, k = np.meshgrid(np.arange(4), np.arange(3), np.arange(2), indexing="ij")
    pts = np.stack([0.1 + i * 0.25, 0.2 + j * 0.25, 0.3 + k * 0.25, np.full(i.shape, 4.5)], -1).reshape(-1, 4)
    np.testing.assert_array_equal(g.reshape(-1), voxnoise.sample(pts, hash="pcg", dtype=np.float32))
    # the same 3D grid at another w differs
    assert np.any(g != voxnoise.grid((0.1, 0.2, 0.3, 9.5), 0.25, (4, 3, 2), hash="pcg"))


def test_grid_bad_input_raises():
    assert voxnoise.grid((0, 0, 0), 1.0, (0, 4, 4)).shape == (0, 4, 4)
    with pytest.raises(ValueError, match="origin has 2"):
        voxnoise.grid((0, 0), 1.0, (2, 2, 2))
    with pytest.raises(ValueError, match="shape must be 3"):
        voxnoise.grid((0, 0, 0), 1.0, (2, 2))
    with pytest.raises(ValueError, match="shape\\[1\\] = -1"):
        voxnoise.grid((0, 0, 0), 1.0, (2, -1, 2))
    with pytest.raises(ValueError, match="not finite"):
        voxnoise.grid((0, float("nan"), 0), 1.0, (2, 2, 2))
    with pytest.raises(ValueError, match="not finite"):
        voxnoise.grid((0, 0, 0), float("inf"), (2, 2, 2))
    with pytest.raises(TypeError):
        voxnoise.grid((0, 0, 0), 1.0, (2.5, 2, 2))
    with pytest.raises(ValueError, match="mode 'factored' exists for 'modified' only"):
        voxnoise.grid((0, 0, 0), 1.0, (2, 2, 2), noise="value-linear", mode="factored")
    with pytest.raises(ValueError, match="unknown hash"):
        voxnoise.grid((0, 0, 0), 1.0, (2, 2, 2), hash="md5")


# ---- Scene ---------------------------------------------------------------------------------

def cli(*args, check=True):
    r = subprocess.run([EXE] + list(args), capture_output=True, text=True)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def test_scene_is_the_command_lines_scene():
    for name in ("cumulus.json", "stratus.json", "loop.json", "wispy.json"):
        path = os.path.join(SRC, "examples", name)
        s = voxnoise.Scene(path)
        assert s.json == cli("cloud", path, "--print-scene").stdout.rstrip("\n")
        # the canonical dict parses back to the same scene
        assert voxnoise.Scene(s.to_dict()) == s
    default = voxnoise.Scene()
    assert default.json == cli("cloud", "--print-scene").stdout.rstrip("\n")
    assert voxnoise.Scene({}) == default
    assert default.frame_range == (1, 48) and default.noise_dims == 4
    assert default.frame_file(7) == "cloud_0007.vdb"
    d = default.to_dict()
    d["domain"]["voxelSize"] = 0.2
    assert voxnoise.Scene(d).voxel_size == 0.2


def test_scene_errors_carry_the_command_lines_message_path_and_line():
    os.makedirs(WORK, exist_ok=True)
    bad = os.path.join(WORK, "bad_scene.json")
    with open(bad, "w") as f:
        f.write('{\n  // a comment\n  "density": {\n    "threshold": "x"\n  }\n}\n')
    r = cli("cloud", bad, "--print-scene", check=False)
    assert r.returncode == 2
    with pytest.raises(voxnoise.SceneError) as e:
        voxnoise.Scene(bad)
    assert isinstance(e.value, ValueError)
    assert "voxnoise cloud: " + str(e.value) == r.stderr.strip()
    assert e.value.path == "/density/threshold" and e.value.line == 4
    with pytest.raises(voxnoise.SceneError) as e:
        voxnoise.Scene({"noise": {"variant": "simplex"}})
    assert e.value.path == "/noise/variant" and e.value.line == 3 and "unknown value \"simplex\"" in str(e.value)
    with pytest.raises(voxnoise.SceneError, match="not valid JSON"):
        voxnoise.Scene.from_json("{ nope")
    with pytest.raises(ValueError, match="NaN or infinite"):
        voxnoise.Scene({"domain": {"voxelSize": float("nan")}})
    with pytest.raises(voxnoise.SceneError, match="/domain/voxelSize"):
        voxnoise.Scene({"domain": {"voxelSize": -1}})
    with pytest.raises(FileNotFoundError, match="scene file not found"):
        voxnoise.Scene(os.path.join(WORK, "no_such.json"))
    with pytest.raises(TypeError):
        voxnoise.Scene(42)


# ---- cloud ---------------------------------------------------------------------------------

SMALL = {
    "domain": {"min": [-1.2, -1.0, 0.0], "max": [1.2, 1.0, 1.8], "voxelSize": 0.08},
    "shape": {"type": "ellipsoid", "center": [0.1, 0.0, 0.9], "radii": [1.0, 0.7, 0.6], "falloff": 0.3,
              "height": {"enabled": False}},
    "animation": {"frames": [1, 3]},
    "outputs": {"temperature": True},
}


def bytes_but_uuid(path):
    data = open(path, "rb").read()
    at = 8 + 4 + 4 + 4 + 1  # magic, file version, library version, has-offsets flag (Archive::writeHeader)
    return data[:at] + data[at + 36:]


def test_cloud_writes_the_files_of_voxnoise_cloud():
    work = os.path.join(WORK, "cloud")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scene_file = os.path.join(work, "small.json")
    with open(scene_file, "w") as f:
        json.dump(SMALL, f)
    cli("cloud", scene_file, "-o", os.path.join(work, "cli"), "--quiet", "--threads", "2")
    calls = []
    frames = voxnoise.cloud(voxnoise.Scene(SMALL), os.path.join(work, "py"), threads=1,
                            progress=lambda done, total, info: calls.append((done, total, info["frame"])))
    assert calls == [(1, 3, 1), (2, 3, 2), (3, 3, 3)]
    assert [f["frame"] for f in frames] == [1, 2, 3] and not any(f["skipped"] for f in frames)
    names = sorted(n for n in os.listdir(os.path.join(work, "cli")) if n.endswith(".vdb"))
    assert names == ["cloud_0001.vdb", "cloud_0002.vdb", "cloud_0003.vdb"]
    assert sorted(n for n in os.listdir(os.path.join(work, "py")) if n.endswith(".vdb")) == names
    for n in names:
        a, b = os.path.join(work, "cli", n), os.path.join(work, "py", n)
        assert bytes_but_uuid(a) == bytes_but_uuid(b), n
        for grid in ("density", "temperature"):
            ga, gb = voxnoise.read_grid(a, grid), voxnoise.read_grid(b, grid)
            assert ga["index_min"] == gb["index_min"] and ga["active_voxels"] == gb["active_voxels"] > 0
            np.testing.assert_array_equal(ga["values"].view(np.uint32), gb["values"].view(np.uint32))
        assert voxnoise.read_grid(b)["active_voxels"] > 1000
        assert voxnoise.info_text(b) == cli("info", b).stdout
    # frames differ from each other (the animation moves)
    assert np.any(voxnoise.read_grid(os.path.join(work, "py", names[0]))["values"] !=
                  voxnoise.read_grid(os.path.join(work, "py", names[2]))["values"])


def test_cloud_reruns_skip_refuse_other_scenes_and_stop_on_a_raising_callback():
    work = os.path.join(WORK, "rerun")
    shutil.rmtree(work, ignore_errors=True)
    scene = voxnoise.Scene(SMALL)
    voxnoise.cloud(scene, work, frames="2-3")
    again = voxnoise.cloud(scene, work, frames=(2, 3))
    assert [f["skipped"] for f in again] == [True, True]
    forced = voxnoise.cloud(scene, work, frames=2, force=True)
    assert [(f["frame"], f["skipped"]) for f in forced] == [(2, False)]
    other = dict(SMALL, density={"threshold": 0.2})
    with pytest.raises(ValueError, match=r"cloud_0002.vdb.*use another output folder, or force=True to overwrite"):
        voxnoise.cloud(other, work, frames=(2, 3))

    class Stop(Exception):
        pass

    def stop(done, total, info):
        raise Stop("enough")

    shutil.rmtree(work)
    with pytest.raises(Stop):
        voxnoise.cloud(scene, work, progress=stop)
    # Frame 1 reports once frame 2 has filled (its file is written while the next frame fills):
    # the run stops there, frame 3 is never started, and nothing partial is left.
    assert sorted(n for n in os.listdir(work) if n.endswith(".vdb")) == ["cloud_0001.vdb", "cloud_0002.vdb"]
    assert sorted(n for n in os.listdir(work) if not n.endswith(".vdb")) == [".voxnoise.lock"]
    assert all(voxnoise.read_grid(os.path.join(work, n))["active_voxels"] > 0 for n in os.listdir(work)
               if n.endswith(".vdb"))
    # A raise at the second report of five frames: frames 1-3 (3 was in flight), never 4 or 5.
    longer = voxnoise.Scene(dict(SMALL, animation={"frames": [1, 5]}))
    calls = []

    def stop_at_two(done, total, info):
        calls.append(info["frame"])
        if done == 2:
            raise Stop("enough")

    shutil.rmtree(work)
    with pytest.raises(Stop):
        voxnoise.cloud(longer, work, progress=stop_at_two)
    assert calls == [1, 2]
    assert sorted(n for n in os.listdir(work) if n.endswith(".vdb")) == ["cloud_0001.vdb", "cloud_0002.vdb",
                                                                          "cloud_0003.vdb"]


def test_cloud_bad_input_raises():
    work = os.path.join(WORK, "bad")
    with pytest.raises(ValueError, match="first frame 3 is after last frame 1"):
        voxnoise.cloud(SMALL, work, frames=(3, 1))
    with pytest.raises(ValueError, match="not a frame range"):
        voxnoise.cloud(SMALL, work, frames="1-x")
    with pytest.raises(ValueError, match="threads: must be 0"):
        voxnoise.cloud(SMALL, work, threads=-2)
    with pytest.raises(ValueError, match="more than the budget"):
        voxnoise.cloud(SMALL, work, max_memory=1000)
    blocker = os.path.join(WORK, "a_file")
    open(blocker, "w").close()
    with pytest.raises(OSError, match="cannot create output folder"):
        voxnoise.cloud(SMALL, os.path.join(blocker, "sub"))
    with pytest.raises(ValueError, match="frames: frame -5 of -5--3 is negative"):
        voxnoise.cloud(SMALL, work, frames="-5--3")
    with pytest.raises(ValueError, match="frames: frame 1000001 of 1-1000001 is past 1000000"):
        voxnoise.cloud(SMALL, work, frames=(1, 1000001))
    with pytest.raises(ValueError, match="raise max_memory"):
        voxnoise.cloud(SMALL, work, max_memory=1000)
    with pytest.raises(ValueError, match="no_such.vdb"):
        voxnoise.read_grid(os.path.join(WORK, "no_such.vdb"))
    with pytest.raises(ValueError, match="damaged|not a .vdb"):
        voxnoise.read_grid(blocker)


def test_progress_gets_the_frame_line_its_fields_and_the_counters():
    work = os.path.join(WORK, "fields")
    shutil.rmtree(work, ignore_errors=True)
    infos = []
    frames = voxnoise.cloud(SMALL, work, frames=(1, 2), progress=lambda done, total, info: infos.append(info))
    assert [i["frame"] for i in infos] == [1, 2] and frames == infos
    for i in infos:
        assert i["done"] in (1, 2) and i["total"] == 2 and not i["skipped"]
        assert i["active_voxels"] > 1000 and i["file_bytes"] == os.path.getsize(i["file"]) > 0
        assert i["seconds"] == pytest.approx(i["fill_seconds"] + i["write_seconds"])
        assert len(i["line"]) <= 120 and i["line"].startswith("frame %d (%d/2): %d active voxels, %s, " % (
            i["frame"], i["done"], i["active_voxels"], os.path.basename(i["file"])))
        assert i["streamed"] == (i["not_streamed"] == "")
        c = i["counters"]
        assert c["domain_voxels"] >= c["voxels_evaluated"] > 0 and c["undecided_voxels"] > 0
        assert 0 <= c["max_value_voxels"] <= i["active_voxels"] and 0 < c["outline_cover"] <= 1
    # Half floats are written by OpenVDB's leaf code: not streamed, and the dict says why.
    half = voxnoise.cloud(dict(SMALL, outputs={"half": True}), os.path.join(work, "half"), frames=1)
    why = half[0]["not_streamed"]
    assert not half[0]["streamed"] and ("half floats" in why or "no fast writer" in why)  # the latter: VOXNOISE_FAST_IO off
    again = voxnoise.cloud(SMALL, work, frames=(1, 2))
    assert [(i["skipped"], i["line"]) for i in again] == [
        (True, "frame 1 (1/2): cloud_0001.vdb is complete for this scene, skipped"),
        (True, "frame 2 (2/2): cloud_0002.vdb is complete for this scene, skipped")]


def test_info_is_a_dict_of_the_files_facts():
    work = os.path.join(WORK, "info")
    shutil.rmtree(work, ignore_errors=True)
    scene = voxnoise.Scene(dict(SMALL, velocity={"enabled": True}))
    voxnoise.cloud(scene, work, frames=2)
    path = os.path.join(work, "cloud_0002.vdb")
    d = voxnoise.info(path)
    assert d["file"] == path and d["file_bytes"] == os.path.getsize(path)
    assert d["metadata"]["voxnoise_frame"] == 2 and json.loads(d["metadata"]["voxnoise_scene"]) == scene.to_dict()
    grids = {g["name"]: g for g in d["grids"]}
    assert sorted(grids) == ["density", "temperature", "velocity"]
    dens = grids["density"]
    dense = voxnoise.read_grid(path)
    assert dens["type"] == "float" and dens["class"] == "fog volume" and dens["half"] is False
    assert dens["active_voxels"] == dense["active_voxels"]
    assert dens["index_bbox"] == [list(dense["index_min"]), list(dense["index_max"])]
    assert dens["voxel_size"] == pytest.approx([0.08, 0.08, 0.08])
    assert dens["value_range"] == [pytest.approx(dense["min"]), pytest.approx(dense["max"])]
    assert grids["velocity"]["type"] == "vec3s" and grids["velocity"]["value_range"] is None
    text = voxnoise.info_text(path)
    assert "active voxels:  %d " % dens["active_voxels"] in text
    with pytest.raises(ValueError, match="no_such.vdb"):
        voxnoise.info(os.path.join(work, "no_such.vdb"))


def test_read_grid_sparse_gives_the_active_voxels_velocity_included():
    work = os.path.join(WORK, "sparse")
    shutil.rmtree(work, ignore_errors=True)
    voxnoise.cloud(dict(SMALL, velocity={"enabled": True}), work, frames=1)
    path = os.path.join(work, "cloud_0001.vdb")
    dense = voxnoise.read_grid(path)
    sp = voxnoise.read_grid(path, grid="density", sparse=True)
    n = sp["active_voxels"]
    assert sp["type"] == "float" and sp["coords"].shape == (n, 3) and sp["values"].shape == (n,) and n == dense["active_voxels"]
    assert sp["coords"].dtype == np.int32 and sp["values"].dtype == np.float32
    # Every active voxel's value is the dense array's at its index; the dense array is 0 elsewhere.
    idx = sp["coords"] - np.array(dense["index_min"])
    np.testing.assert_array_equal(dense["values"][idx[:, 0], idx[:, 1], idx[:, 2]], sp["values"])
    rest = dense["values"].copy()
    rest[idx[:, 0], idx[:, 1], idx[:, 2]] = 0
    assert not rest.any()
    assert len({tuple(c) for c in sp["coords"].tolist()}) == n
    vel = voxnoise.read_grid(path, grid="velocity", sparse=True)
    assert vel["type"] == "vec3s" and vel["values"].shape == (n, 3) and vel["values"].dtype == np.float32
    # The velocity grid lies on the density's active voxels.
    assert sorted(map(tuple, vel["coords"].tolist())) == sorted(map(tuple, sp["coords"].tolist()))
    assert np.all(np.isfinite(vel["values"])) and np.any(vel["values"] != 0)
    # Messages name read_grid's arguments, not the command line's options.
    with pytest.raises(ValueError) as e:
        voxnoise.read_grid(path, grid="velocity")
    assert "sparse=True" in str(e.value) and "--grid" not in str(e.value)
    with pytest.raises(ValueError) as e:
        voxnoise.read_grid(path, grid="smoke", sparse=True)
    assert "grid 'smoke' not found; the file has: density, temperature, velocity (choose one with grid=...)" in str(e.value)
    assert "--grid" not in str(e.value)
