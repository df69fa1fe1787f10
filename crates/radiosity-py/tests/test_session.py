"""The package against the command line (bit for bit), the numpy builder against the OBJ
loader, closed forms through the builder, errors, progress and cancellation."""

import _thread
import pathlib
import json
import math
import subprocess
import signal
import threading
import time

import numpy as np
import pytest

import radiosity

# The report's only field that is not a result: the wall time of the solve.
TIMED = {"seconds"}


def without_timing(report: dict) -> dict:
    report = json.loads(json.dumps(report))
    for key in TIMED:
        report["solver"].pop(key, None)
    return report


def test_the_cornell_box_through_python_is_the_command_lines_to_the_bit(cli, scenes, tmp_path):
    scene = scenes / "cornell_box.json"
    subprocess.run(
        [cli, "bake", scene, "-o", tmp_path / "cli.glb", "--report", tmp_path / "cli.json", "--quiet"],
        check=True,
    )
    subprocess.run(
        [cli, "render", scene, "-o", tmp_path / "cli.exr", "--quiet", "--width", "96", "--height", "96"],
        check=True,
    )
    session = radiosity.Session(radiosity.load(scene))
    assert session.solve() == "converged"
    ours = session.report()
    theirs = json.loads((tmp_path / "cli.json").read_text())
    assert without_timing(ours) == without_timing(theirs)
    # Every float the same bits, not merely equal after rounding: compare the text too.
    assert json.dumps(without_timing(ours), sort_keys=True) == json.dumps(without_timing(theirs), sort_keys=True)
    assert session.bake(tmp_path / "py.glb") == [str(tmp_path / "py.glb")]
    assert (tmp_path / "py.glb").read_bytes() == (tmp_path / "cli.glb").read_bytes()
    image = session.render(tmp_path / "py.exr", width=96, height=96)
    assert image.shape == (96, 96, 3) and image.dtype == np.float32
    assert (tmp_path / "py.exr").read_bytes() == (tmp_path / "cli.exr").read_bytes()


def test_a_session_takes_a_path_and_the_command_lines_settings(cli, scenes, tmp_path):
    scene = scenes / "cornell_box.json"
    flags = ["--elements", "2000", "--form-factors", "raycast", "--stop", "0.01", "--seed", "7"]
    subprocess.run(
        [cli, "bake", scene, "-o", tmp_path / "cli.ply", "--report", tmp_path / "cli.json", "--quiet", *flags],
        check=True,
    )
    session = radiosity.Session(
        str(scene), elements=2000, method="raycast", stop=0.01, seed=7
    )
    session.solve()
    assert without_timing(session.report()) == without_timing(json.loads((tmp_path / "cli.json").read_text()))
    session.bake(tmp_path / "py.ply")
    assert (tmp_path / "py.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()


def read_obj(path):
    """The Cornell box OBJ's objects, vertices, faces and materials, read here in Python."""
    objects, positions, current = {}, [], None
    material = None
    for line in path.read_text().splitlines():
        words = line.split("#")[0].split()
        if not words:
            continue
        if words[0] == "o":
            current = objects.setdefault(words[1], [])
        elif words[0] == "usemtl":
            material = words[1]
        elif words[0] == "v":
            positions.append([float(w) for w in words[1:4]])
        elif words[0] == "f":
            current.append(([int(w.split("/")[0]) - 1 for w in words[1:]], material))
    materials, name = {}, None
    for line in path.with_suffix(".mtl").read_text().splitlines():
        words = line.split("#")[0].split()
        if not words:
            continue
        if words[0] == "newmtl":
            name = words[1]
            materials[name] = {"Kd": (0.5, 0.5, 0.5), "Ke": (0.0, 0.0, 0.0)}
        elif words[0] in ("Kd", "Ke"):
            materials[name][words[0]] = tuple(float(w) for w in words[1:4])
    return objects, np.array(positions), materials


def test_the_numpy_builder_gives_the_obj_loaders_solution(scenes):
    objects, positions, materials = read_obj(scenes / "cornell_box.obj")
    builder = radiosity.SceneBuilder("cornell (numpy)")
    ids = {
        name: builder.material(name, reflectance=m["Kd"], emission=m["Ke"])
        for name, m in materials.items()
    }
    for name, faces in objects.items():
        used = sorted({i for face, _ in faces for i in face})
        local = {g: k for k, g in enumerate(used)}
        builder.mesh(
            name,
            positions[used].astype(np.float32),
            [[local[i] for i in face] for face, _ in faces],
            np.array([ids[m] for _, m in faces]),
        )
    built = builder.build()
    loaded = radiosity.load(scenes / "cornell_box.obj")
    assert built.object_names == loaded.object_names
    assert built.n_polygons == loaded.n_polygons == 17
    results = []
    for scene in (built, loaded):
        session = radiosity.Session(scene, elements=3000, stop=0.01)
        session.solve()
        results.append(without_timing(session.report()))
    assert results[0] == results[1]


def test_a_point_light_over_a_floor_gives_the_closed_form(tmp_path):
    # A 4 × 4 floor of reflectance 0.5, a light of intensity I at height h over its centre:
    # directly below, E = I / h² and L = ρ E / π (Cohen & Wallace eq. 2.18).
    rho, intensity, h = 0.5, 3.0, 1.5
    builder = radiosity.SceneBuilder("lamp over a floor")
    grey = builder.material("grey", reflectance=(rho, rho, rho))
    builder.mesh(
        "floor",
        np.array([[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], dtype=np.float64),
        np.array([[0, 1, 2, 3]]),
        grey,
    )
    builder.point_light("lamp", (0.0, h, 0.0), (intensity,) * 3)
    session = radiosity.Session(builder.build(), element_size=0.05, method="analytic")
    assert session.solve() in ("converged", "nothing-to-shoot")
    elements = session.elements()
    centre = np.argmin(np.linalg.norm(elements["centroid"], axis=1))
    expected = rho * intensity / (math.pi * h * h)
    assert elements["radiance"][centre] == pytest.approx([expected] * 3, rel=2e-3)
    # The elements' area-weighted mean is the report's per-object mean.
    area = elements["area"]
    mean = (elements["radiance"] * area[:, None]).sum(axis=0) / area.sum()
    assert mean == pytest.approx(session.report()["objects"][0]["radiance"], rel=1e-9)
    # The same floor as the caller's own two triangles: the transfer keeps the mean.
    vertices = np.array([[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], dtype=np.float32)
    transfer = session.onto("floor", vertices, np.array([[0, 1, 2], [0, 2, 3]]))
    assert transfer.values.shape == (4, 3) and transfer.coverage == pytest.approx(1.0)
    # The transfer keeps the mean of the display mesh's linear field, which is the elements'
    # mean to the vertex averaging's difference.
    v = transfer.values.astype(np.float64)
    onto_mean = (2 * v[0] + v[1] + 2 * v[2] + v[3]) / 6  # two equal triangles share corners 0, 2
    assert onto_mean == pytest.approx(linear_mean(session.objects()[0]), rel=1e-5)
    assert onto_mean == pytest.approx(mean, rel=1e-3)
    assert transfer.relative_rms > 0.1  # four corners cannot hold a pool of light


def linear_mean(baked) -> np.ndarray:
    """The area-weighted mean of a baked object's radiance, linear over each triangle."""
    corners = baked.vertices.astype(np.float64)[baked.triangles]
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    radiance = baked.radiance.astype(np.float64)[baked.triangles].mean(axis=1)
    return (radiance * area[:, None]).sum(axis=0) / area.sum()


def test_results_are_numpy_arrays_of_the_display_mesh(scenes):
    session = radiosity.Session(scenes / "cornell_box.json", elements=1500, stop=0.05)
    session.solve()
    objects = session.objects()
    assert [o.name for o in objects] == session.scene.object_names
    for o in objects:
        n = o.vertices.shape[0]
        assert o.vertices.shape == o.normals.shape == o.radiance.shape == o.radiosity.shape == (n, 3)
        assert o.vertices.dtype == np.float32 and o.triangles.dtype == np.uint32
        assert o.triangles.max() < n
        assert o.radiosity == pytest.approx(math.pi * o.radiance, rel=1e-6)
        assert np.allclose(np.linalg.norm(o.normals, axis=1), 1.0, atol=1e-5)
    e = session.elements()
    assert e["radiosity"].shape == (session.n_elements, 3)
    assert set(np.unique(e["object"])) == set(range(len(objects)))


def test_bad_input_raises_with_the_librarys_message(tmp_path, scenes):
    with pytest.raises(radiosity.SceneError, match="nowhere.obj"):
        radiosity.load(tmp_path / "nowhere.obj")
    (tmp_path / "bad.mtl").write_text("newmtl m\nKd 0.5 oops 0.5\n")
    (tmp_path / "bad.obj").write_text("mtllib bad.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 3 2\n")
    with pytest.raises(radiosity.SceneError, match=r"bad\.mtl:2.*oops"):
        radiosity.load(tmp_path / "bad.obj")
    assert issubclass(radiosity.SceneError, radiosity.RadiosityError)
    builder = radiosity.SceneBuilder()
    m = builder.material("m", reflectance=(0.5, 0.5, 0.5))
    with pytest.raises(ValueError, match=r"faces\[0\] names vertex 3"):
        builder.mesh("a", np.zeros((3, 3)), [[0, 1, 3]], m)
    with pytest.raises(ValueError, match="not finite"):
        builder.mesh("a", [[0, 0, 0], [1, 0, float("nan")], [0, 0, 1]], [[0, 2, 1]], m)
    with pytest.raises(ValueError, match="material 4 has not been added"):
        builder.mesh("a", np.eye(3), [[0, 1, 2]], 4)
    with pytest.raises(radiosity.SceneError, match="reflectance"):
        builder.material("too bright", reflectance=(1.5, 0.5, 0.5))
        builder.mesh("b", np.eye(3), [[0, 2, 1]], 1)
        builder.point_light("lamp", (0, 1, 0), (1, 1, 1))
        builder.build()
    with pytest.raises(ValueError, match="hemicube"):
        radiosity.Session(scenes / "furnace.json", method="radiance-magic")
    with pytest.raises(ValueError, match=r"stop must be a number in \(0, 1\)"):
        radiosity.Session(scenes / "furnace.json", stop=2.0)
    session = radiosity.Session(scenes / "furnace.json", elements=96, max_shots=1)
    session.solve()
    with pytest.raises(radiosity.RadiosityError, match="glb"):
        session.bake(tmp_path / "out.txt")
    with pytest.raises(ValueError, match=r"\.glb"):
        session.bake(tmp_path / "out.ply", onto="input")
    with pytest.raises(ValueError, match="no object named 'lid'"):
        session.onto("lid", np.eye(3), [[0, 1, 2]])
    assert not (tmp_path / "out.txt").exists()


def test_progress_sees_every_shot_and_may_stop_the_solve(scenes):
    session = radiosity.Session(scenes / "cornell_box.json", elements=2000, stop=0.01)
    seen = []

    def progress(step):
        seen.append(step)
        return len(seen) < 5

    assert session.solve(progress=progress) == "cancelled"
    assert [s.shots for s in seen] == [1, 2, 3, 4, 5] and session.shots == 5
    assert seen[-1].unshot_fraction == session.unshot_fraction
    step = session.step()
    assert step.shots == 6 and session.shots == 6
    assert session.solve() == "converged" and session.unshot_fraction < 0.01
    assert session.step() is None
    with pytest.raises(ZeroDivisionError):
        radiosity.Session(scenes / "cornell_box.json", elements=500).solve(progress=lambda s: 1 / 0)


@pytest.mark.parametrize("threads", [None, 1])
def test_ctrl_c_stops_the_solve_and_keeps_the_solution(scenes, threads):
    # With `threads` the shooting runs on a worker of the session's own pool, and Python
    # delivers signals to this thread only: it must still stop at once.
    session = radiosity.Session(scenes / "cornell_box.json", elements=20000, stop=1e-6, threads=threads)
    # Python's own Ctrl-C handler, as at a terminal: a process started in the background by a
    # shell without job control begins with SIGINT ignored, and then `interrupt_main` does
    # nothing.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            session.solve()
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert 0 < session.shots
    assert session.unshot_fraction > 1e-6
    assert time.perf_counter() - started < 5.0, "Ctrl-C did not stop the solve"
    assert session.report()["solver"]["shots"] == session.shots


def test_threads_give_the_same_bits(scenes):
    reports = []
    for threads in (1, 2):
        session = radiosity.Session(scenes / "cornell_box.json", elements=1500, stop=0.01, threads=threads)
        session.solve()
        reports.append(without_timing(session.report()))
    assert reports[0] == reports[1]


def test_the_readmes_python_example_runs(tmp_path, monkeypatch, capsys):
    text = (pathlib.Path(__file__).resolve().parents[3] / "README.md").read_text()
    example = text.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(example, "README.md", "exec"), {})
    assert (tmp_path / "corner.glb").stat().st_size > 0
    assert (tmp_path / "corner.exr").stat().st_size > 0
    radiance = json.loads(capsys.readouterr().out.strip().split("\r")[-1].split("\n")[-1])
    assert len(radiance) == 3 and radiance[0] > radiance[2] > 0  # the red wall bleeds onto the floor


@pytest.mark.parametrize(
    "scene, flags, keywords, outputs",
    [
        # A glTF document baked onto itself, textures kept.
        ("tests/data/gltf/textured_box.glb", ["--onto", "input"], {"onto": "input"}, ["out.glb"]),
        # An OBJ scene's own polygons as a glb, light rather than radiance in COLOR_0.
        ("scenes/cornell_box.json", ["--onto", "input", "--colours", "light"],
         {"onto": "input", "colours": "light"}, ["out.glb"]),
        # A shared lightmap atlas: the glb, its EXR and its PNG.
        ("scenes/cornell_box.json", ["--lightmap", "128", "--lightmap-png"],
         {"lightmap": 128, "lightmap_png": True},
         ["out.glb", "out_lightmap.exr", "out_lightmap.png"]),
        # A glTF document lightmapped in charts made for it, hierarchy kept.
        ("tests/data/gltf/textured_box.glb", ["--lightmap", "128"], {"lightmap": 128},
         ["out.glb", "out_lightmap.exr"]),
        # The author's lit materials kept, the irradiance through MOZ_lightmap.
        ("tests/data/gltf/textured_box.glb", ["--lightmap-texel", "40", "--lightmap-material", "moz"],
         {"lightmap_texel": 40.0, "lightmap_material": "moz"}, None),
        # One atlas per object; the elements as an OBJ with its MTL.
        ("scenes/cornell_box.json", ["--lightmap-texel", "0.05"], {"lightmap_texel": 0.05}, None),
        ("scenes/cornell_box.json", [], {}, ["out.obj", "out.mtl"]),
    ],
)
def test_every_kind_of_bake_writes_the_command_lines_bytes(cli, tmp_path, scene, flags, keywords, outputs):
    root = pathlib.Path(__file__).resolve().parents[3]
    name = outputs[0] if outputs else "out.glb"
    (tmp_path / "cli").mkdir()
    (tmp_path / "py").mkdir()
    common = ["--elements", "1500", "--stop", "0.02"]
    subprocess.run([cli, "bake", root / scene, "-o", tmp_path / "cli" / name, "--quiet", *common, *flags], check=True)
    session = radiosity.Session(root / scene, elements=1500, stop=0.02)
    session.solve()
    written = session.bake(tmp_path / "py" / name, **keywords)
    made = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert sorted(pathlib.Path(w).name for w in written) == made
    if outputs:
        assert made == sorted(outputs)
    for file in made:
        assert (tmp_path / "py" / file).read_bytes() == (tmp_path / "cli" / file).read_bytes(), file


def test_the_gil_is_released_while_solving(scenes):
    # A Python thread counts while a solve runs without a callback; were the GIL held, it
    # would stand still until the solve returned.
    session = radiosity.Session(scenes / "cornell_box.json", elements=6000, stop=1e-4, threads=1)
    counts, done = [0], threading.Event()

    def count():
        while not done.is_set():
            counts[0] += 1

    worker = threading.Thread(target=count)
    worker.start()
    try:
        # The thread's own pace first, while this one sleeps (which releases the GIL).
        time.sleep(0.2)
        base = counts[0]
        time.sleep(0.3)
        pace = (counts[0] - base) / 0.3
        before, started = counts[0], time.perf_counter()
        session.solve()
        seconds = time.perf_counter() - started
        during = counts[0] - before
    finally:
        done.set()
        worker.join()
    assert seconds > 0.2, "the solve is too short to tell"
    assert during > 0.2 * pace * seconds, (during, pace, seconds)


def srgb_decode(c):
    c = c / 255.0
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


@pytest.mark.parametrize("as_file", [False, True])
def test_a_textured_floor_reflects_its_texels(tmp_path, as_file):
    # A 4 × 4 floor whose texture is a red texel on its left and a green one on its right,
    # under a lamp of intensity I at height h over its centre: an element at (x, 0, z) reads
    # L = ρ · I · h / (π d³), d² = x² + z² + h², ρ the texture's decoded sRGB value there.
    root = pathlib.Path(__file__).resolve().parents[3]
    texels = np.array([[[200, 30, 30], [30, 160, 40]]], dtype=np.uint8)
    intensity, h = 3.0, 1.5
    builder = radiosity.SceneBuilder("textured floor")
    if as_file:
        texture = root / "tests/data/textured_box/checker.png"
    else:
        texture = texels
    floor = builder.material("floor", reflectance_texture=texture)
    corners = np.array([[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]], dtype=np.float64)
    uvs = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], dtype=np.float64)  # u along x
    builder.mesh("floor", corners, [[0, 1, 2, 3]], floor, uvs=uvs)
    builder.point_light("lamp", (0.0, h, 0.0), (intensity,) * 3)
    session = radiosity.Session(builder.build(), element_size=0.05, method="analytic")
    session.solve()
    if as_file:
        # The checker file is read: the elements' reflectance takes its two tones (a checker
        # of dark and light squares), below 1.
        reflectance = session.elements()["reflectance"][:, 0]
        assert reflectance.max() < 1.0
        assert reflectance.max() > 3 * reflectance.min(), (reflectance.min(), reflectance.max())
        return
    elements = session.elements()
    decoded = np.array([[srgb_decode(c) for c in texel] for texel in texels[0]])
    for x in (-1.0, 1.0):
        k = np.argmin(np.linalg.norm(elements["centroid"] - np.array([x, 0.0, 0.0]), axis=1))
        cx, _, cz = elements["centroid"][k].astype(np.float64)
        # The texture read bilinearly (texel centres at u = 1/4 and 3/4, repeating), linear
        # over the element, and times the factor just below 1.
        u = (cx + 2.0) / 4.0
        t = (u - 0.25) / 0.5 % 2.0
        left = 1.0 - t if t <= 1.0 else t - 1.0
        rho = 0.999 * (left * decoded[0] + (1.0 - left) * decoded[1])
        d2 = cx * cx + h * h + cz * cz
        expected = rho * intensity * h / (math.pi * d2**1.5)
        assert elements["reflectance"][k] == pytest.approx(rho, rel=1e-4), (cx, elements["reflectance"][k], rho)
        assert elements["radiance"][k] == pytest.approx(expected, rel=2e-3), (cx, elements["radiance"][k], expected)


def test_bake_arguments_the_command_line_refuses_are_refused(scenes, tmp_path):
    session = radiosity.Session(scenes / "furnace.json", elements=96, max_shots=1)
    session.solve()
    for keywords, message in [
        ({"lightmap_texel": float("nan")}, "density"),
        ({"lightmap_texel": -1.0}, "density"),
        ({"lightmap": 4}, "8 to 16384"),
        ({"exposure": float("inf")}, "finite"),
    ]:
        out = tmp_path / "out.glb"
        with pytest.raises((ValueError, radiosity.RadiosityError), match=message):
            session.bake(out, **keywords)
        assert not out.exists()
    with pytest.raises(ValueError, match="finite"):
        session.render(exposure=float("nan"))


def test_odd_input_warns_through_pythons_warnings(tmp_path):
    (tmp_path / "odd.mtl").write_text("newmtl m\nKd 0.5 0.5 0.5\nmap_Kd missing.png\nnewmtl lamp\nKe 1 1 1\n")
    (tmp_path / "odd.obj").write_text(
        "mtllib odd.mtl\nusemtl m\nv 0 0 0\nv 0 0 1\nv 1 0 1\nv 1 0 0\nf 1 2 3 4\n"
        "usemtl lamp\nv 0 1 0\nv 1 1 0\nv 1 1 1\nv 0 1 1\nf 5 6 7 8\n"
    )
    with pytest.warns(radiosity.RadiosityWarning, match="missing.png"):
        scene = radiosity.load(tmp_path / "odd.obj")
    assert any("missing.png" in w for w in scene.warnings)
    assert issubclass(radiosity.RadiosityWarning, UserWarning)


def _layered_ply(path: pathlib.Path, n: int) -> list[tuple[list[float], list[float]]]:
    """A PLY of `n` vertices with two light groups, as `bake` writes one; its layers."""
    layers = [([0.1 * i, 0.2, 0.3], [0.05, 0.01 * i, 0.4]) for i in range(n)]
    groups = {"groups": [{"name": "Lamp A", "key": "LAMP_A"}, {"name": "sky", "key": "SKY"}],
              "objects": [{"name": "floor", "radiosity": [3.0, 3.0, 3.0], "radiance": [1.0, 1.0, 1.0],
                           "groups": {"Lamp A": {"radiosity": [1.0, 1.0, 1.0], "radiance": [0.25, 0.25, 0.25]},
                                      "sky": {"radiosity": [2.0, 2.0, 2.0], "radiance": [0.75, 0.75, 0.75]}}}]}
    lines = ["ply", "format ascii 1.0", "comment generated by radiosity test",
             "comment radiosity exposure_scale 1", "comment radiosity layers " + json.dumps(groups),
             f"element vertex {n}", *[f"property float {p}" for p in ("x", "y", "z")],
             *[f"property uchar {p}" for p in ("red", "green", "blue")],
             *[f"property float radiance_{k}{c}" for k in ("", "lamp_a_", "sky_") for c in "rgb"],
             "element face 0", "property list uchar int vertex_indices", "end_header"]
    for i, (a, b) in enumerate(layers):
        total = [x + y for x, y in zip(a, b)]
        lines.append(" ".join(str(v) for v in [i, 0, 0, 0, 0, 0, *total, *a, *b]))
    path.write_text("\n".join(lines) + "\n")
    return layers


def test_relight_scales_each_group_as_the_command_line_does(cli, tmp_path):
    baked = tmp_path / "baked.ply"
    layers = _layered_ply(baked, 5)
    scales = {"Lamp A": 2.0, "sky": (0.0, 1.0, 0.5)}
    report = radiosity.relight(baked, tmp_path / "py.ply", scales, report=tmp_path / "py.json")
    assert report == json.loads((tmp_path / "py.json").read_text())
    assert report["relight"]["groups"] == ["Lamp A", "sky"]
    assert report["objects"][0]["radiosity"] == [2.0, 4.0, 3.0]
    rows = (tmp_path / "py.ply").read_text().split("end_header\n")[1].splitlines()
    for row, (a, b) in zip(rows, layers):
        values = [float(v) for v in row.split()]
        expected = [2.0 * a[c] + (0.0, 1.0, 0.5)[c] * b[c] for c in range(3)]
        assert values[6:9] == pytest.approx(expected, rel=1e-6, abs=1e-7)
    subprocess.run([cli, "relight", baked, "-o", tmp_path / "cli.ply", "--set", "Lamp A=2",
                    "--set", "sky=0,1,0.5"], check=True)
    assert (tmp_path / "cli.ply").read_bytes() == (tmp_path / "py.ply").read_bytes()
    with pytest.raises(radiosity.RadiosityError, match='"moon".*"Lamp A", "sky"'):
        radiosity.relight(baked, tmp_path / "bad.ply", {"moon": 2.0})
    with pytest.raises(ValueError, match="scale"):
        radiosity.relight(baked, tmp_path / "bad.ply", {"sky": -1.0})
    assert not (tmp_path / "bad.ply").exists()


def test_groups_keyword_takes_the_scene_settings_names(scenes):
    assert radiosity.Session(scenes / "lamp_room.json", groups="all", elements=50).n_elements > 0
    with pytest.raises(ValueError, match="bogus"):
        radiosity.Session(scenes / "lamp_room.json", groups="bogus")


def test_objects_carry_each_light_groups_radiance_summing_to_the_total(scenes):
    # The lamp room names no groups: "lights" keeps one per light.
    session = radiosity.Session(scenes / "lamp_room.json", elements=300, max_shots=30, groups="lights")
    session.solve()
    for o in session.objects():
        assert list(o.radiance_groups) == ["lamp", "reading_spot"]
        assert all(a.shape == o.radiance.shape and a.dtype == np.float32 for a in o.radiance_groups.values())
        np.testing.assert_allclose(sum(o.radiance_groups.values()), o.radiance, rtol=1e-5, atol=1e-7)
    alone = radiosity.Session(scenes / "lamp_room.json", elements=300, max_shots=30, groups="all")
    alone.solve()
    assert all(o.radiance_groups == {} for o in alone.objects())
