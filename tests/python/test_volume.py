"""Volume (tetrahedral) meshes through the module: read_volume, write_mesh with T, exact round
trips through every volume format and the boundary surface read_mesh gives."""

import numpy as np
import pytest

import arap


def two_tets():
    """Two tetrahedra on a shared face, with coordinates whose digits are long."""
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    V += np.random.default_rng(3).uniform(-0.01, 0.01, V.shape)
    T = np.array([[0, 1, 2, 3], [0, 2, 1, 4]], dtype=np.int64)
    return V, T


@pytest.mark.parametrize("name", ["m.mesh", "m.msh", "m.node", "m.ele"])
def test_volume_round_trip(tmp_path, name):
    V, T = two_tets()
    arap.write_mesh(tmp_path / name, V, T=T)
    V2, T2, F2 = arap.read_volume(tmp_path / name)
    assert np.array_equal(V2, V) and np.array_equal(T2, T)
    assert F2.shape == (6, 3)  # 8 faces less the shared one
    # read_mesh gives the same vertices and the boundary as the faces.
    V3, F3 = arap.read_mesh(tmp_path / name)
    assert np.array_equal(V3, V) and np.array_equal(F3, F2)


def test_boundary_faces_outward(tmp_path):
    V, T = two_tets()
    arap.write_mesh(tmp_path / "m.mesh", V, T=T)
    _, _, F = arap.read_volume(tmp_path / "m.mesh")
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    enclosed = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
    six = [np.dot(V[t[1]] - V[t[0]], np.cross(V[t[2]] - V[t[0]], V[t[3]] - V[t[0]])) for t in T]
    assert enclosed == pytest.approx(sum(abs(v) for v in six) / 6, rel=1e-12)
    assert enclosed > 0


def test_volume_errors(tmp_path):
    V, T = two_tets()
    with pytest.raises(ValueError, match="F .* or T"):
        arap.write_mesh(tmp_path / "m.mesh", V)
    with pytest.raises(ValueError, match=r"T\[1, 3\] = 9 is out of range"):
        arap.write_mesh(tmp_path / "m.mesh", V, T=np.array([[0, 1, 2, 3], [0, 1, 2, 9]]))
    with pytest.raises(ValueError, match="give T"):
        arap.write_mesh(tmp_path / "m.node", V, F=np.array([[0, 1, 2]]))
    arap.write_mesh(tmp_path / "s.obj", V, F=np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="no tetrahedra"):
        arap.read_volume(tmp_path / "s.obj")
    (tmp_path / "bad.mesh").write_text("MeshVersionFormatted 2\nDimension 3\nVertices 1\n0 x 0 0\n")
    with pytest.raises(ValueError, match=r"bad.mesh:4: bad number 'x'"):
        arap.read_volume(tmp_path / "bad.mesh")


def tet_bar(n):
    """A 1 × 1 × n bar of unit cubes, each split into six tetrahedra around its main diagonal."""
    V = np.array([[x, y, z] for z in range(n + 1) for y in (0, 1) for x in (0, 1)], dtype=float)
    T = []
    for z in range(n):
        c = [4 * z + k for k in range(4)] + [4 * (z + 1) + k for k in range(4)]  # corners
        for a, b in [(1, 3), (3, 2), (2, 6), (6, 4), (4, 5), (5, 1)]:
            T.append([c[0], c[a], c[b], c[7]])
    T = np.array(T, dtype=np.int64)
    six = np.einsum("ij,ij->i", V[T[:, 1]] - V[T[:, 0]],
                    np.cross(V[T[:, 2]] - V[T[:, 0]], V[T[:, 3]] - V[T[:, 0]]))
    T[six < 0] = T[six < 0][:, [0, 2, 1, 3]]
    return V, T


@pytest.mark.parametrize("energy", ["elements", "spokes"])
def test_a_volume_solver_matches_deform(tmp_path, energy):
    """Solver(V, T=...) solves the tetrahedra, as deform() does on the same scenario (and unlike
    a solve of the boundary surface alone); from_scenario passes a volume's T on."""
    V, T = tet_bar(6)
    fixed, handle = np.arange(4), np.arange(24, 28)
    target = arap.Transform(translate=(0.0, 1.5, -1.0), axis=(1, 0, 0), degrees=40,
                            pivot=V[handle].mean(axis=0))
    solver = arap.Solver(V, fixed=fixed, handles=[handle], energy=energy, weights="cotan",
                         backend="cpu", T=T)
    pose = solver.solve([target], tolerance=1e-12)
    assert solver.converged
    six = np.einsum("ij,ij->i", pose[T[:, 1]] - pose[T[:, 0]],
                    np.cross(pose[T[:, 2]] - pose[T[:, 0]], pose[T[:, 3]] - pose[T[:, 0]]))
    assert (six > 0).all()

    arap.write_mesh(tmp_path / "bar.mesh", V, T=T)
    scenario = {"mesh": "bar.mesh", "energy": energy, "weights": "cotan",
                "fixed": fixed.tolist(),
                "handles": [{"vertices": handle.tolist(), "translate": [0.0, 1.5, -1.0],
                             "rotate": {"axis": [1, 0, 0], "degrees": 40,
                                        "pivot": V[handle].mean(axis=0).tolist()}}]}
    (tmp_path / "bar.json").write_text(__import__("json").dumps(scenario))
    loaded = arap.load_scenario(tmp_path / "bar.json")
    assert np.array_equal(loaded.T, T)
    deformed, _ = arap.deform(loaded, tolerance=1e-12, backend="cpu")
    diagonal = np.linalg.norm(V.max(axis=0) - V.min(axis=0))
    assert np.abs(deformed - pose).max() <= 1e-9 * diagonal
    again = arap.Solver.from_scenario(loaded, backend="cpu").solve([target], tolerance=1e-12)
    assert np.abs(again - pose).max() <= 1e-9 * diagonal
    # The boundary surface alone bends differently: the interior's tetrahedra matter.
    surface = arap.Solver(V, loaded.F, fixed, [handle], energy=energy, weights="cotan",
                          backend="cpu").solve([target], tolerance=1e-12)
    assert np.abs(surface - pose).max() > 1e-4 * diagonal


def test_a_solver_takes_faces_or_tetrahedra():
    V, T = tet_bar(2)
    with pytest.raises(ValueError, match="F .* or T"):
        arap.Solver(V)
    with pytest.raises(ValueError, match="F .* or T"):
        arap.Solver(V, np.array([[0, 1, 2]]), T=T)
    with pytest.raises(ValueError, match=r"T\[0, 3\] = 99 is out of range"):
        arap.Solver(V, T=np.array([[0, 1, 2, 99]]))
