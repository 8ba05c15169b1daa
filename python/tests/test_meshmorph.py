"""The Python package against independent readers and the command line.

Round trips with meshio and pyvista objects (no file between); a file meshmorph
writes read back by meshio; a morph through Python equal to the command's output;
a motion given as a dict equal to the same spec's file; sources and displacements
as arrays; exceptions carrying the path and line.
"""
import json
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import meshmorph

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PLATE = os.path.join(ROOT, "examples/hole2d/plate_with_hole.msh")
MOTION = os.path.join(ROOT, "examples/hole2d/motion.toml")
BLOCK = os.path.join(ROOT, "examples/hole3d/block_with_cavity.msh")
DECK = os.path.join(ROOT, "fixtures/bracket.bdf")
BIN = os.environ.get("MESHMORPH_BIN", os.path.join(ROOT, "target/debug/meshmorph"))


def test_read_gives_numpy_arrays():
    m = meshmorph.read(DECK)
    assert m.points.shape == (14, 3) and m.points.dtype == np.float64
    assert [t for t, _ in m.cells] == ["hexahedron", "wedge", "tetra", "quad", "triangle", "line"]
    assert m.cells[0][1].shape == (1, 8)
    assert list(m.point_ids[:3]) == [1, 2, 3]
    assert m.n_cells == 6 and len(m.cell_ids) == 6


def test_points_and_cells_are_read_only_views_that_outlive_their_name():
    m = meshmorph.read(BLOCK)
    p, (_, first) = m.points, m.cells[0]
    # Views of one buffer, not a copy each time.
    assert np.shares_memory(p, m.points) and np.shares_memory(first, m.cells[0][1])
    assert not p.flags.writeable and not first.flags.writeable
    with pytest.raises(ValueError):
        p[0, 0] = 1.0
    expected = meshmorph.read(BLOCK).points.copy()
    del m
    import gc
    gc.collect()
    # The arrays keep the mesh they view alive.
    np.testing.assert_array_equal(p, expected)
    assert first.max() < len(p)


def test_meshio_and_pyvista_get_arrays_they_can_change():
    meshio = pytest.importorskip("meshio")
    pv = pytest.importorskip("pyvista")
    ours = meshmorph.read(BLOCK)
    m = meshmorph.to_meshio(ours)
    m.points[0, 0] += 1.0
    m.cells[0].data[0, 0] = m.cells[0].data[0, 0]
    assert ours.points[0, 0] == m.points[0, 0] - 1.0
    grid = meshmorph.to_pyvista(ours)
    grid.points[0, 0] += 1.0
    assert ours.points[0, 0] == grid.points[0, 0] - 1.0
    assert grid.n_cells == ours.n_cells and grid.n_points == ours.n_points
    # VTK's own cells: the first block's first cell, node for node.
    assert list(grid.get_cell(0).point_ids) == ours.cells[0][1][0].tolist()


def test_meshio_round_trip_and_meshio_reads_our_file(tmp_path):
    meshio = pytest.importorskip("meshio")
    ours = meshmorph.read(BLOCK)
    theirs = meshio.read(BLOCK)
    back = meshmorph.from_meshio(theirs)
    # Gmsh's points and tetrahedra, read by meshio, as meshmorph reads them.
    np.testing.assert_array_equal(back.points, ours.points)
    assert [t for t, _ in back.cells] == ["tetra"] == [t for t, _ in ours.cells if t == "tetra"]
    np.testing.assert_array_equal(back.cells[0][1], dict(ours.cells)["tetra"])
    # A file we write, read by meshio.
    path = tmp_path / "block.vtu"
    ours.write(str(path))
    read = meshio.read(path)
    np.testing.assert_allclose(read.points, ours.points, rtol=0, atol=0)
    m = meshmorph.to_meshio(ours)
    assert {b.type for b in m.cells} == {t for t, _ in ours.cells}


def test_pyvista_round_trip_keeps_cells_and_volumes():
    pytest.importorskip("pyvista")
    ours = meshmorph.read(BLOCK)
    grid = meshmorph.to_pyvista(ours)
    assert grid.n_points == ours.n_points and grid.n_cells == ours.n_cells
    # VTK measures every tetrahedron positive: the node order is VTK's.
    vols = grid.compute_cell_sizes(length=False, area=False).cell_data["Volume"]
    tets = np.asarray(grid.celltypes) == 10
    assert (vols[tets] > 0).all()
    back = meshmorph.from_pyvista(grid)
    np.testing.assert_array_equal(back.points, ours.points)
    assert [t for t, _ in back.cells] == [t for t, _ in ours.cells]


def test_morph_equals_the_command(tmp_path):
    out = tmp_path / "plate.vtu"
    subprocess.run([BIN, "--quiet", "morph", PLATE, "-o", str(out), "--motion", MOTION],
                   check=True)
    cli = meshmorph.read(str(out))
    moved, report = meshmorph.morph(meshmorph.read(PLATE), motion=MOTION)
    np.testing.assert_allclose(moved.points, cli.points, rtol=0, atol=1e-15)
    np.testing.assert_allclose(moved.point_data["displacement"],
                               cli.point_data["displacement"], rtol=0, atol=1e-15)
    assert report["method"] == "rbf" and report["inverted"] == 0
    assert report["max_displacement"] == pytest.approx(
        np.linalg.norm(moved.point_data["displacement"], axis=1).max(), abs=1e-15)


def test_a_dict_motion_is_the_spec_file():
    with open(MOTION, "rb") as f:
        spec = tomllib.load(f)
    plate = meshmorph.read(PLATE)
    a, _ = meshmorph.morph(plate, motion=MOTION)
    b, _ = meshmorph.morph(plate, motion=spec)
    np.testing.assert_array_equal(a.points, b.points)


def boundary_nodes(mesh):
    """Nodes on edges that one triangle alone uses: the plate's outer edge and hole."""
    tris = dict(mesh.cells)["triangle"]
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    return np.unique(unique[counts == 1])


def test_sources_and_displacements_as_arrays():
    plate = meshmorph.read(PLATE)
    a, _ = meshmorph.morph(plate, motion=MOTION)
    d = a.point_data["displacement"]
    # The spec prescribes every boundary node (the hole's move, the rest stay):
    # the same sources and targets as arrays give the same morph.
    sources = boundary_nodes(plate)
    assert len(sources) > 12 and np.linalg.norm(d[sources], axis=1).max() > 0
    mask = np.zeros(plate.n_points, dtype=bool)
    mask[sources] = True
    b, report = meshmorph.morph(plate, sources=mask, displacements=d[sources])
    np.testing.assert_allclose(b.points, a.points, rtol=0, atol=1e-12)
    assert report["final_source_error"] < 1e-12
    c, _ = meshmorph.morph(plate, sources=sources, displacements=d[sources])
    np.testing.assert_array_equal(b.points, c.points)


def test_errors_carry_path_line_and_option(tmp_path):
    bad = os.path.join(ROOT, "fixtures/bad/truncated_binary.vtk")
    with pytest.raises(meshmorph.FormatError) as e:
        meshmorph.read(bad)
    assert e.value.path == bad and e.value.line == 11
    rows = tmp_path / "rows.csv"
    rows.write_text("1, 0.1, zero, 0\n")
    spec = {"group": [{"select": {"all_boundary": True}, "motion": {"displacement_file": str(rows)}}]}
    with pytest.raises(meshmorph.FormatError) as e:
        meshmorph.morph(meshmorph.read(PLATE), motion=spec)
    assert e.value.path == str(rows) and e.value.line == 1
    with pytest.raises(meshmorph.OptionError) as e:
        meshmorph.morph(meshmorph.read(PLATE), motion=MOTION, kernel="nope")
    assert e.value.option == "kernel"
    with pytest.raises(meshmorph.OptionError) as e:
        meshmorph.morph(meshmorph.read(PLATE), motion=MOTION, colour="red")
    assert e.value.option == "option"
    assert issubclass(meshmorph.FormatError, meshmorph.MeshmorphError)


def test_quality_matches_the_command(tmp_path):
    out = tmp_path / "q.vtu"
    subprocess.run([BIN, "--quiet", "quality", PLATE, "-o", str(out), "--metrics",
                    "scaled_jacobian,min_angle"], check=True)
    cli = meshmorph.read(str(out)).cell_data
    q = meshmorph.quality(meshmorph.read(PLATE), metrics=["scaled_jacobian", "min_angle"])
    for k in q:
        np.testing.assert_array_equal(q[k], cli[k])


def test_mesh_from_arrays_writes_and_reads_back(tmp_path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    m = meshmorph.Mesh(pts, [("tetra", np.array([[0, 1, 2, 3]]))],
                       cell_data={"v": np.array([2.5])}, point_ids=[10, 11, 12, 13])
    path = tmp_path / "t.bdf"
    m.write(str(path))
    back = meshmorph.read(str(path))
    np.testing.assert_array_equal(back.points, pts)
    assert list(back.point_ids) == [10, 11, 12, 13]
    with pytest.raises(meshmorph.MeshmorphError):
        meshmorph.Mesh(pts, [("tetra", np.array([[0, 1, 2, 9]]))])


def test_the_readme_example_runs(tmp_path, monkeypatch):
    text = open(os.path.join(ROOT, "README.md")).read()
    block = text.split("```python\n", 1)[1].split("```", 1)[0]
    for name in ("fixtures", "examples"):
        os.symlink(os.path.join(ROOT, name), tmp_path / name)
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(block, "README.md", "exec"), scope)
    for k in range(3):
        m = meshmorph.read(str(tmp_path / f"plate-{k}.vtu"))
        assert m.n_points == 25
    assert scope["report"]["inverted"] == 0
    assert scope["report"]["max_displacement"] == pytest.approx(0.3)


def test_meshio_reads_decks_and_cases_through_meshmorph(tmp_path):
    meshio = pytest.importorskip("meshio")
    assert meshmorph.register_meshio() == ["meshmorph-nastran", "meshmorph-fluent"]
    ours = meshmorph.read(DECK)
    m = meshio.read(DECK)
    # GRID 13 is in a cylindrical system: meshmorph's point, not the raw fields
    # meshio's own reader would give.
    np.testing.assert_array_equal(m.points, ours.points)
    assert m.points[12].tolist() != [1.0, 90.0, 2.0]
    assert [b.type for b in m.cells] == [t for t, _ in ours.cells]
    # Fluent, which meshio has no reader of: a case meshmorph writes, read by meshio.
    case = tmp_path / "block.cas"
    meshmorph.read(BLOCK).write(str(case))
    m = meshio.read(case)
    assert sum(len(b.data) for b in m.cells if b.type == "tetra") == 3441
    # And meshio writes a deck through meshmorph.
    out = tmp_path / "out.bdf"
    meshio.write(out, meshio.read(DECK))
    # Small fields: 8 characters a coordinate.
    np.testing.assert_allclose(meshmorph.read(str(out)).points, ours.points, rtol=0, atol=1e-12)


def test_a_morpher_reevaluation_equals_a_fresh_morph():
    plate = meshmorph.read(PLATE)
    sources = boundary_nodes(plate)
    hole = np.linalg.norm(plate.points[sources, :2] - 0.5, axis=1) < 0.3
    assert 0 < hole.sum() < len(sources)
    morpher = meshmorph.Morpher(plate, sources, kernel="tps")
    for k, shift in enumerate([0.02, 0.05, -0.03]):
        d = np.zeros((len(sources), 3))
        d[hole, 0] = shift
        d[hole, 1] = 0.5 * shift * k
        again = morpher.morph(d)
        fresh, _ = meshmorph.morph(plate, sources=sources, displacements=d, kernel="tps")
        np.testing.assert_allclose(again.points, fresh.points, rtol=0, atol=1e-12)
        np.testing.assert_allclose(again.point_data["displacement"][sources], d, atol=0)
    with pytest.raises(meshmorph.MorphError):
        meshmorph.Morpher(plate, sources, method="idw")
    with pytest.raises(meshmorph.MorphError):
        morpher.morph(np.zeros((3, 3)))


def test_a_morph_error_says_its_kind():
    plate = meshmorph.read(PLATE)
    with pytest.raises(meshmorph.MorphError) as caught:
        meshmorph.morph(
            plate, sources=[0, 1, 2], displacements=np.zeros((3, 3)), kernel="tps", poly="none"
        )
    assert caught.value.kind == "ill_posed"
    assert caught.value.group is None and caught.value.step is None
    assert "linear polynomial" in str(caught.value)


def test_pyvista_reads_decks_through_meshmorph_once_registered():
    pv = pytest.importorskip("pyvista")
    pytest.importorskip("meshio")
    meshmorph.register_meshio()
    # pyvista has no Nastran reader of its own and falls back to meshio, which now
    # reads through meshmorph: GRID 13's cylindrical coordinates are converted.
    grid = pv.read(DECK)
    ours = meshmorph.read(DECK)
    np.testing.assert_array_equal(np.asarray(grid.points), ours.points)
    assert grid.n_cells == ours.n_cells


def test_pyvista_reads_decks_and_cases_through_meshmorph_once_registered(tmp_path):
    pv = pytest.importorskip("pyvista")
    if not hasattr(pv, "register_reader"):
        pytest.skip("pyvista without register_reader")
    registered = meshmorph.register_pyvista()
    assert ".bdf" in registered and ".cas" in registered and ".dat" not in registered
    grid = pv.read(DECK)
    ours = meshmorph.read(DECK)
    np.testing.assert_array_equal(np.asarray(grid.points), ours.points)
    assert grid.n_cells == ours.n_cells
    case = tmp_path / "block.cas"
    subprocess.run([BIN, "--quiet", "convert", os.path.join(ROOT, "examples/hole3d/block_with_cavity.msh"),
                    str(case)], check=True)
    grid = pv.read(str(case))
    ours = meshmorph.read(str(case))
    np.testing.assert_array_equal(np.asarray(grid.points), ours.points)
    assert "fluent:zone" in grid.cell_data
    # A Gmsh .msh still reads as Gmsh (by its content).
    gmsh = pv.read(os.path.join(ROOT, "examples/hole3d/block_with_cavity.msh"))
    assert gmsh.n_points == meshmorph.read(os.path.join(ROOT, "examples/hole3d/block_with_cavity.msh")).n_points


def slow_morph_inputs(tmp_path):
    """Every node of a 16^3 lattice a source (4,096): a dense RBF system whose fit
    takes seconds in the debug build the tests use (over 0.1 s in a release one);
    the mesh, the sources and their displacements."""
    pv = pytest.importorskip("pyvista")
    path = tmp_path / "lattice.vtu"
    pv.ImageData(dimensions=(16, 16, 16)).cast_to_unstructured_grid().save(path)
    m = meshmorph.read(str(path))
    d = np.zeros((m.n_points, 3))
    d[:, 2] = 0.01 * m.points[:, 0]
    return m, np.arange(m.n_points), d


def test_ctrl_c_interrupts_a_long_morph(tmp_path):
    import _thread
    import threading
    import time

    m, sources, d = slow_morph_inputs(tmp_path)
    timer = threading.Timer(0.1, _thread.interrupt_main)
    timer.start()
    started = time.perf_counter()
    try:
        # Raised from inside the morph: a morph done before the timer would return
        # and fail this `raises`.
        with pytest.raises(KeyboardInterrupt):
            meshmorph.morph(m, sources=sources, displacements=d)
    finally:
        timer.cancel()
    assert time.perf_counter() - started < 2.0


def work_threads():
    """The ids of the package's work threads alive in this process (by name; an
    earlier test's abandoned work may still be among them)."""
    ids = set()
    for task in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{task}/comm") as f:
                if f.read().strip() == "meshmorph-work":
                    ids.add(task)
        except OSError:
            pass
    return ids


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs /proc")
def test_an_interrupted_morph_stops_its_work(tmp_path):
    """After Ctrl-C the abandoned morph stops at its next increment, not at its
    end: twenty increments of a 4,096-source fit (seconds each in a debug build)
    would run for minutes; the work thread is gone within the increment."""
    import _thread
    import threading
    import time

    m, sources, d = slow_morph_inputs(tmp_path)
    before = work_threads()
    timer = threading.Timer(0.1, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            started = time.perf_counter()
            meshmorph.morph(m, sources=sources, displacements=d, steps=20)
    finally:
        timer.cancel()
    interrupted = time.perf_counter()
    ours = work_threads() - before
    while ours & work_threads() and time.perf_counter() - interrupted < 60:
        time.sleep(0.1)
    stopped = time.perf_counter() - interrupted
    one_step = time.perf_counter() - started
    assert not ours & work_threads(), "the work thread still runs after 60 s"
    # Timed against one fresh single-step morph of the same system: the stop came
    # within about one increment, far from twenty.
    t = time.perf_counter()
    meshmorph.morph(m, sources=sources, displacements=d)
    step = time.perf_counter() - t
    assert stopped < 3 * step + 1.0, (stopped, step, one_step)


def test_audit_is_the_commands_json(tmp_path):
    """meshmorph.audit gives the report `meshmorph audit --json -` prints, an
    unreadable file among the rest reported, not raised."""
    bad = tmp_path / "broken.bdf"
    bad.write_text("GRID    1       0       1.0     abc     0.0\n")
    deck = os.path.join(ROOT, "fixtures/bracket.bdf")
    paths = [deck, PLATE, str(bad)]
    report = meshmorph.audit(paths, fail_if=["scaled_jacobian<0.2"])
    cli = subprocess.run([BIN, "audit", *paths, "--fail-if", "scaled_jacobian<0.2", "--json", "-"],
                         capture_output=True, text=True)
    assert cli.returncode == 2, cli.stderr
    assert report == json.loads(cli.stdout)
    assert report["summary"]["files"] == 3 and report["summary"]["error"] == 1
    assert [f["status"] for f in report["files"]][2] == "error"
    assert "broken.bdf" in report["files"][2]["error"]
