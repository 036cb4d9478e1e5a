"""ARAP (as-rigid-as-possible) surface deformation on numpy arrays.

The solver is the one ``arap deform`` and the editor use (a CHOLMOD factor of the global step
per constrained set, accelerated (L-BFGS) local/global iterations, the stopping rule of the
README's Convergence section), with the local step on the CPU or the GPU. Long calls release the
GIL, so threads solve in parallel, and Ctrl+C stops a solve with KeyboardInterrupt.

Arrays: ``V`` is (n, 3) float64 positions, ``F`` (m, 3) integer vertex indices; other dtypes
and non-contiguous arrays are converted, and every result is a new array. Vertex indices are
0-based in the mesh file's vertex order.

Errors: ``ValueError`` for bad input (shapes, non-finite values, indices out of range, a
connected component without a constrained vertex, a matrix that is not positive definite, a
malformed file), ``OSError`` when a file cannot be read or written, ``RuntimeError`` when a
requested GPU is not there. Messages are the command-line tool's.
"""

from __future__ import annotations

import json as _json
import os as _os

from . import _arap
from ._arap import Scenario, Solver, Transform

__all__ = [
    "Scenario",
    "Solver",
    "Transform",
    "deform",
    "load_scenario",
    "read_mesh",
    "read_volume",
    "render",
    "write_mesh",
]


def read_mesh(path):
    """Reads a mesh file: OBJ, PLY (ASCII or binary), OFF, STL, or a volume format (Medit .mesh,
    TetGen .node/.ele, Gmsh .msh), by extension; a volume's ``F`` is its boundary surface.

    Returns ``(V, F)``: (n, 3) float64 positions in the file's vertex order (nothing welded,
    except STL, whose corners are welded by exact position) and (m, 3) int64 triangles
    (polygons split into fans). Raises OSError when the file cannot be read, ValueError when its
    contents are broken (the message says ``FILE:LINE: what is wrong``).
    """
    return _arap.read_mesh(_os.fspath(path))


def read_volume(path):
    """Reads a tetrahedral mesh: Medit .mesh, TetGen .node/.ele (either names the pair) or Gmsh
    .msh (2.2 or 4.1 ASCII).

    Returns ``(V, T, F)``: (n, 3) float64 positions in the file's vertex order, (t, 4) int64
    tetrahedra in the file's order, and (m, 3) int64 boundary triangles facing outward.
    Raises OSError when the file cannot be read, ValueError when its contents are broken or it
    holds a surface (no tetrahedra).
    """
    return _arap.read_volume(_os.fspath(path))


def write_mesh(path, V, F=None, T=None):
    """Writes ``V`` (n, 3) with ``F`` (m, 3) triangles or ``T`` (t, 4) tetrahedra, atomically.

    By extension: .obj, .ply, .mesh, .msh, or .node/.ele (TetGen: both files are written). A
    volume (``T``) written to .obj or .ply is its boundary surface, with every vertex.
    Coordinates are written in the shortest digits that read back to the same double, so
    ``read_mesh``/``read_volume`` give back exactly ``V``. Raises ValueError for bad arrays,
    both or neither of ``F`` and ``T``, or an extension not listed, OSError when the file cannot
    be written.
    """
    _arap.write_mesh(_os.fspath(path), V, F, T)


def load_scenario(path, mesh_root=""):
    """Loads a scenario file (the JSON of ``arap deform``) and reads the mesh it names.

    The mesh is looked up against ``mesh_root`` when given, then the scenario's folder, then
    its parent. The returned ``Scenario`` has ``name``, ``path``, ``mesh_path``, ``energy``,
    ``weights``, ``sr_alpha``, ``V``, ``F``, ``fixed``, ``handles`` (index arrays) and
    ``targets`` (one ``Transform`` per handle group). OSError for a missing or unreadable file,
    ValueError for a broken one or indices that do not fit the mesh.
    """
    return _arap.load_scenario(_os.fspath(path), _os.fspath(mesh_root))


def deform(scenario, *, tolerance=1e-8, max_iterations=None, accel="lbfgs",
           accel_window=5, backend="auto", device="", mesh_root=""):
    """Deforms a scenario as ``arap deform`` does; returns ``(pose, report)``.

    ``scenario`` is a path or a ``Scenario`` from ``load_scenario``. The run starts from the
    rest pose with the handle targets pasted in and goes until converged (``tolerance``: the
    estimated RMS distance to the solution as a fraction of the bounding-box diagonal; 0 runs
    every iteration) or ``max_iterations``. ``pose`` is (n, 3) float64; ``report`` is the dict
    ``arap deform --report`` writes (vertices, faces, free_vertices, backend, backend_fallback,
    solver, ordering, factorize_ms, accel, accel_window, tolerance, converged, iterations,
    energy, ...).

    It runs the command's own code, so pose and report are those of ``arap deform`` with the
    same options. A run cannot be stopped part way: Ctrl+C during it raises
    KeyboardInterrupt once it returns (``Solver.solve`` stops between iterations).
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, mesh_root)
    pose, report = _arap.deform(scenario, tolerance, max_iterations, accel, accel_window,
                                backend, device)
    return pose, _json.loads(report)


def render(V, F, path, width=1280, height=800, *, rest=None, fixed=None, handles=None,
           show_rest=False, device=""):
    """Renders the mesh to a PNG without a window, as ``arap render`` does.

    ``V`` (n, 3) is the pose drawn and ``F`` (m, 3) its triangles; ``rest`` (n, 3), when given,
    is framed with it and drawn as a faint wireframe with ``show_rest``. ``fixed`` vertices are
    drawn blue and ``handles`` (a list of index arrays) orange. The camera is the home view over
    both poses; 4x MSAA and ambient occlusion. Uses Vulkan (lavapipe where there is no GPU):
    RuntimeError when there is no device, OSError when the file cannot be written.
    """
    _arap.render(V, F, _os.fspath(path), width, height, rest, fixed, handles, show_rest, device)


def _solver_from_scenario(cls, scenario, backend="auto", device=""):
    """A Solver for a loaded Scenario: its mesh (a volume's tetrahedra), constraints, energy and
    weights."""
    volume = len(scenario.T) > 0
    return cls(scenario.V, None if volume else scenario.F, scenario.fixed, scenario.handles,
               energy=scenario.energy, weights=scenario.weights, sr_alpha=scenario.sr_alpha,
               dimension=scenario.dimension, backend=backend, device=device,
               T=scenario.T if volume else None)


Solver.from_scenario = classmethod(_solver_from_scenario)


def _solver_report(self, scenario="", mesh=""):
    """The last solve's report as a dict, with the fields of ``arap deform --report``."""
    return _json.loads(self._report_json(scenario, mesh))


Solver.report = _solver_report
