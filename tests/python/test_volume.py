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
