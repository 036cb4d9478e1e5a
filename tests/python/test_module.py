"""The module on its own: files, array conversion, the solver's factor reuse, bad inputs,
threads and Ctrl+C."""

import _thread
import os
import signal
import threading
import time

import numpy as np
import pytest

import arap


def grid(nx=30, ny=6):
    """A flat nx by ny grid of vertices in the xy plane, 1 unit per cell, as (V, F)."""
    xs, ys = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float), indexing="ij")
    V = np.stack([xs.ravel(), ys.ravel(), np.zeros(nx * ny)], axis=1)
    F = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b, c, d = i * ny + j, (i + 1) * ny + j, (i + 1) * ny + j + 1, i * ny + j + 1
            F += [[a, b, c], [a, c, d]]
    return V, np.array(F, dtype=np.int64)


def bend_problem(nx=30, ny=6):
    V, F = grid(nx, ny)
    fixed = np.arange(ny)                       # the first column
    handle = np.arange((nx - 1) * ny, nx * ny)  # the last
    target = arap.Transform(translate=(0, 0, nx / 4), axis=(0, 1, 0), degrees=-30,
                            pivot=V[handle].mean(axis=0))
    return V, F, fixed, [handle], [target]


# Files -------------------------------------------------------------------------------------

def test_write_read_round_trip_is_exact(tmp_path):
    V, F = grid(5, 4)
    V = V + np.random.default_rng(0).normal(size=V.shape) * 1e-3  # digits that need all 17
    for ext in (".obj", ".ply"):
        path = tmp_path / ("m" + ext)
        arap.write_mesh(path, V, F)
        V2, F2 = arap.read_mesh(path)
        assert V2.dtype == np.float64 and V2.shape == V.shape
        assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_reads_off_and_stl(tmp_path):
    off = tmp_path / "t.off"
    off.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n")
    V, F = arap.read_mesh(off)
    assert V.shape == (4, 3) and F.tolist() == [[0, 1, 2], [0, 2, 3]]
    stl = tmp_path / "t.stl"
    stl.write_text("solid t\n"
                   "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\n"
                   "endloop\nendfacet\n"
                   "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 0\n"
                   "endloop\nendfacet\nendsolid t\n")
    V, F = arap.read_mesh(stl)
    assert V.shape == (4, 3) and F.shape == (2, 3)  # corners welded


def test_file_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        arap.read_mesh(tmp_path / "missing.obj")
    with pytest.raises(OSError):
        arap.read_mesh(tmp_path)
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(ValueError, match="bad.obj"):
        arap.read_mesh(bad)
    V, F = grid(3, 3)
    with pytest.raises(OSError):
        arap.write_mesh(tmp_path / "no" / "such" / "folder.obj", V, F)
    with pytest.raises(ValueError, match="expected .obj, .ply, .mesh"):
        arap.write_mesh(tmp_path / "m.stl", V, F)
    with pytest.raises(FileNotFoundError):
        arap.load_scenario(tmp_path / "missing.json")
    broken = tmp_path / "broken.json"
    broken.write_text("{ not json")
    with pytest.raises(ValueError, match="broken.json"):
        arap.load_scenario(broken)
    arap.write_mesh(tmp_path / "g.obj", V, F)
    out_of_range = tmp_path / "range.json"
    out_of_range.write_text('{"name": "r", "mesh": "g.obj", "fixed": [0, 99], "handles": []}')
    with pytest.raises(ValueError, match="out of range"):
        arap.load_scenario(out_of_range)
    no_mesh = tmp_path / "nomesh.json"
    no_mesh.write_text('{"name": "r", "mesh": "absent.obj", "fixed": [0], "handles": []}')
    with pytest.raises(FileNotFoundError, match="absent.obj"):
        arap.deform(no_mesh)


# Arrays ------------------------------------------------------------------------------------

def test_arrays_of_other_layouts_and_dtypes_are_converted():
    V, F, fixed, handles, targets = bend_problem()
    reference = arap.Solver(V, F, fixed, handles, backend="cpu").solve(targets)
    wide = np.zeros((V.shape[0], 6))
    wide[:, ::2] = V  # a strided, non-contiguous view
    variants = [
        (np.asfortranarray(V), F.astype(np.int32)),
        (wide[:, ::2], F.astype(np.uint32)),
        (V.tolist(), F.tolist()),
        (V.astype(np.float32).astype(np.float64), np.asfortranarray(F)),
    ]
    for V2, F2 in variants:
        pose = arap.Solver(V2, F2, fixed.astype(np.int16), [h.astype(np.uint64) for h in handles],
                           backend="cpu").solve(targets)
        assert np.array_equal(pose, reference)
    pose32 = arap.Solver(V.astype(np.float32), F, fixed, handles, backend="cpu").solve(targets)
    assert pose32.dtype == np.float64 and np.array_equal(pose32, reference)  # V is exact in f32
    assert pose32.flags.c_contiguous and pose32.flags.owndata


def test_results_are_new_arrays():
    V, F, fixed, handles, targets = bend_problem()
    solver = arap.Solver(V, F, fixed, handles, backend="cpu")
    pose = solver.solve(targets)
    pose[:] = 0
    assert not np.array_equal(solver.pose, pose)
    assert np.array_equal(V, grid()[0])  # the input is untouched


# Solver ------------------------------------------------------------------------------------

def test_targets_reuse_the_factor_and_a_new_set_refactors():
    V, F, fixed, handles, targets = bend_problem()
    solver = arap.Solver(V, F, fixed, handles, backend="cpu")
    first = solver.solve(targets)
    assert solver.factorizations == 1 and solver.timings["refactorized"]
    assert solver.converged and solver.iterations > 2
    handle = handles[0]
    assert np.allclose(first[handle], targets[0].apply(V[handle]), atol=1e-12)
    # Dragging: new targets, warm start from the last pose, same factor.
    for dz in (1.0, 2.0, 3.0):
        pose = solver.solve([(0.0, 0.0, dz)], initial=solver.pose)
        assert solver.timings["refactorized"] is False and solver.timings["factorize_ms"] == 0
        assert np.allclose(pose[handle], V[handle] + [0, 0, dz], atol=1e-12)
        assert np.array_equal(pose[fixed], V[fixed])
    assert solver.factorizations == 1
    # The same set in other groups: no refactorization; another set: one.
    solver.set_constraints(fixed, [handle[:3], handle[3:]])
    solver.solve([(0, 0, 1), (0, 0, 1)])
    assert solver.factorizations == 1
    solver.set_constraints(np.concatenate([fixed, [6]]), handles)
    solver.solve([(0, 0, 1)])
    assert solver.factorizations == 2 and solver.timings["refactorized"]
    assert solver.free_vertices == V.shape[0] - len(fixed) - 1 - len(handle)


def test_solve_report_and_history():
    V, F, fixed, handles, targets = bend_problem()
    solver = arap.Solver(V, F, fixed, handles, energy="spokes_and_rims",
                         weights="cotan_clamped", backend="cpu")
    solver.solve(targets, max_iterations=5, tolerance=0, accel="none")
    assert solver.iterations == 5 and not solver.converged
    energies = [it["energy"] for it in solver.history]
    assert all(b <= a * (1 + 1e-12) for a, b in zip(energies, energies[1:]))  # never rises
    report = solver.report("grid", "")
    assert report["energy_type"] == "spokes_and_rims" and report["weights"] == "cotan_clamped"
    assert report["accel"] == "none" and len(report["iterations"]) == 5
    assert report["energy"] == solver.energy


def test_zero_iterations_pastes_the_targets():
    V, F, fixed, handles, targets = bend_problem()
    solver = arap.Solver(V, F, fixed, handles, backend="cpu")
    pose = solver.solve(targets, max_iterations=0)
    free = np.setdiff1d(np.arange(len(V)), np.concatenate([fixed, handles[0]]))
    assert np.array_equal(pose[free], V[free]) and solver.iterations == 0
    assert np.allclose(pose[handles[0]], targets[0].apply(V[handles[0]]))


# Bad input ---------------------------------------------------------------------------------

def test_bad_inputs_raise_value_error():
    V, F, fixed, handles, targets = bend_problem()
    nan = V.copy()
    nan[3, 1] = np.nan
    cases = [
        (lambda: arap.Solver(V[:, :2], F, fixed, handles), "shape"),
        (lambda: arap.Solver(nan, F, fixed, handles), r"V\[3\] is not finite"),
        (lambda: arap.Solver(V, F[:, :2], fixed, handles), "shape"),
        (lambda: arap.Solver(V, F + 1000, fixed, handles), "out of range"),
        (lambda: arap.Solver(V, -F, fixed, handles), "out of range"),
        (lambda: arap.Solver(V, F.astype(float), fixed, handles), "integers"),
        (lambda: arap.Solver(V, F[:0], fixed, handles), "no faces"),
        (lambda: arap.Solver(V, F, [0, 10**6], handles), r"fixed\[1\]"),
        (lambda: arap.Solver(V, F, fixed, [[-1]]), r"handles\[0\]\[0\]"),
        (lambda: arap.Solver(V, F, fixed, handles, energy="springs"), "unknown energy"),
        (lambda: arap.Solver(V, F, fixed, handles, weights="mean"), "unknown weights"),
        (lambda: arap.Solver(V, F, fixed, handles, backend="tpu"), "unknown backend"),
        (lambda: arap.Solver(V, F, fixed, handles, sr_alpha=float("nan")), "sr_alpha"),
    ]
    for make, message in cases:
        with pytest.raises(ValueError, match=message):
            make()
    solver = arap.Solver(V, F, fixed, handles, backend="cpu")
    solve_cases = [
        (lambda: solver.solve([]), "expected 1 targets"),
        (lambda: solver.solve([(0, 0, float("inf"))]), "not finite"),
        (lambda: solver.solve([arap.Transform(axis=(0, 0, 0), degrees=10)]), "axis"),
        (lambda: solver.solve([(1, 2)]), "3 numbers"),
        (lambda: solver.solve([{"translate": [0, 0, 1], "scale": 2}]), "unknown key"),
        (lambda: solver.solve(targets, tolerance=-1), "tolerance"),
        (lambda: solver.solve(targets, max_iterations=-2), "max_iterations"),
        (lambda: solver.solve(targets, accel="newton"), "accel"),
        (lambda: solver.solve(targets, accel_window=0), "accel_window"),
        (lambda: solver.solve(targets, initial=V[:5]), "initial"),
        (lambda: solver.solve(targets, initial=nan), "not finite"),
        (lambda: solver.set_constraints([len(V)], handles), "out of range"),
    ]
    for call, message in solve_cases:
        with pytest.raises(ValueError, match=message):
            call()
    assert solver.solve(targets).shape == V.shape  # still usable after every refusal


def test_unsolvable_systems_raise_value_error():
    V, F = grid(4, 4)
    # Two copies side by side: the second has no constrained vertex.
    V2 = np.vstack([V, V + [10, 0, 0]])
    F2 = np.vstack([F, F + len(V)])
    with pytest.raises(ValueError, match="component"):
        arap.Solver(V2, F2, fixed=[0, 1, 2], backend="cpu").solve()
    with pytest.raises(ValueError, match="free"):
        arap.Solver(V, F, fixed=np.arange(len(V)), backend="cpu").solve()


# Threads and Ctrl+C ------------------------------------------------------------------------

def test_two_threads_solve_at_once():
    problems = [bend_problem(30, 6), bend_problem(24, 8)]
    expected = [arap.Solver(V, F, f, h, backend="cpu").solve(t, max_iterations=300, tolerance=0)
                for V, F, f, h, t in problems]
    results = [None, None]

    def work(k):
        V, F, f, h, t = problems[k]
        results[k] = arap.Solver(V, F, f, h, backend="cpu").solve(t, max_iterations=300,
                                                                   tolerance=0)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for got, want in zip(results, expected):
        assert got is not None
        assert np.abs(got - want).max() < 1e-9  # warm starts aside, the same iterations


def test_the_gil_is_released_during_a_solve():
    V, F, fixed, handles, targets = bend_problem(60, 20)
    solver = arap.Solver(V, F, fixed, handles, backend="cpu")
    solver.solve(targets, max_iterations=1)  # factored before the measured solve
    count = [0]
    marks = {}
    stop = threading.Event()

    def solve():
        marks["before"] = count[0]
        solver.solve(targets, initial=V, max_iterations=400, tolerance=0)
        marks["after"] = count[0]
        stop.set()

    thread = threading.Thread(target=solve)
    thread.start()
    while not stop.is_set():
        count[0] += 1
    thread.join()
    # Holding the GIL for the whole solve would leave the counter where it was.
    assert marks["after"] - marks["before"] > 1000


def _interrupt_during_a_long_solve(send):
    V, F, fixed, handles, targets = bend_problem(60, 20)
    solver = arap.Solver(V, F, fixed, handles, backend="cpu")
    timer = threading.Timer(0.5, send)
    timer.start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        solver.solve(targets, tolerance=0, max_iterations=100000)  # minutes if not stopped
    timer.join()
    assert time.monotonic() - start < 30
    # Still usable, and gives what a fresh solver gives.
    pose = solver.solve(targets)
    assert solver.converged
    fresh = arap.Solver(V, F, fixed, handles, backend="cpu").solve(targets)
    assert np.abs(pose - fresh).max() < 1e-6 * np.linalg.norm(V.max(0) - V.min(0))


def test_ctrl_c_interrupts_a_solve():
    _interrupt_during_a_long_solve(_thread.interrupt_main)


def test_sigint_interrupts_a_solve():
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    _interrupt_during_a_long_solve(lambda: os.kill(os.getpid(), signal.SIGINT))


# Rendering ---------------------------------------------------------------------------------

def test_render_writes_a_png(tmp_path):
    V, F, fixed, handles, targets = bend_problem()
    pose = arap.Solver(V, F, fixed, handles, backend="cpu").solve(targets)
    path = tmp_path / "bend.png"
    try:
        arap.render(pose, F, path, width=160, height=100, rest=V, fixed=fixed, handles=handles,
                    show_rest=True)
    except RuntimeError as e:
        pytest.skip(f"no Vulkan device: {e}")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(data[16:20], "big") == 160 and int.from_bytes(data[20:24], "big") == 100
    with pytest.raises(ValueError, match="width"):
        arap.render(V, F, tmp_path / "x.png", width=0)
    with pytest.raises(ValueError, match="png"):
        arap.render(V, F, tmp_path / "x.jpg")
    with pytest.raises(OSError):
        arap.render(V, F, tmp_path / "missing" / "x.png", width=16, height=16)


def test_a_planar_solver_keeps_its_plane_and_matches_deform(tmp_path):
    """dimension=2 solves a flat mesh in its plane (rotations about z), as `arap deform` does
    for a planar scenario; asked of a mesh that is not flat, it is refused."""
    V, F = grid(12, 4)
    fixed, handle = np.arange(4), np.arange(44, 48)
    target = arap.Transform(translate=(1.0, 2.0, 0.0), axis=(0, 0, 1), degrees=40,
                            pivot=V[handle].mean(axis=0))
    planar = arap.Solver(V, F, fixed, [handle], energy="elements", dimension=2, backend="cpu")
    pose = planar.solve([target], tolerance=1e-12)
    assert planar.converged and np.array_equal(pose[:, 2], np.zeros(len(V)))
    assert np.allclose(pose[handle], target.apply(V[handle]), atol=1e-12)
    # The same problem as a scenario file: deform() resolves it to 2D and agrees.
    arap.write_mesh(tmp_path / "grid.obj", V, F)
    scenario = {"mesh": "grid.obj", "energy": "elements", "weights": "cotan",
                "fixed": fixed.tolist(),
                "handles": [{"vertices": handle.tolist(), "translate": [1.0, 2.0, 0.0],
                             "rotate": {"axis": [0, 0, 1], "degrees": 40,
                                        "pivot": V[handle].mean(axis=0).tolist()}}]}
    (tmp_path / "s.json").write_text(__import__("json").dumps(scenario))
    loaded = arap.load_scenario(tmp_path / "s.json")
    assert loaded.dimension == 2
    again = arap.Solver.from_scenario(loaded, backend="cpu").solve([target], tolerance=1e-12)
    assert np.allclose(again, pose, atol=1e-10)
    lifted = V.copy()
    lifted[5, 2] = 0.5
    with pytest.raises(ValueError, match="not planar"):
        arap.Solver(lifted, F, fixed, [handle], dimension=2)
    with pytest.raises(ValueError, match="dimension 4"):
        arap.Solver(V, F, fixed, [handle], dimension=4)
