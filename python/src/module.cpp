// `_arap`: the native part of the `arap` Python package (see python/arap/__init__.py for the
// documented interface). numpy arrays in and out; every long call releases the interpreter.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "arap/volume.hpp"
#include "deform_job.hpp"
#include "deform_report.hpp"
#include "render.hpp"
#include "solver.hpp"

namespace py = pybind11;

namespace pyarap {

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

[[noreturn]] void raiseOsError(int error, const std::string& message) {
  // OSError(errno, message) picks the subclass (FileNotFoundError, PermissionError, ...).
  PyObject* args = Py_BuildValue("(is)", error, message.c_str());
  if (args) {
    PyErr_SetObject(PyExc_OSError, args);
    Py_DECREF(args);
  }
  throw py::error_already_set();
}

/// Why `path` cannot be read as a file (an errno), or 0 when it can be opened: then a failure
/// to read it is about its contents.
int unreadable(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return ENOENT;
  if (std::filesystem::is_directory(status)) return EISDIR;
  if (!std::filesystem::is_regular_file(status)) return EINVAL;
  if (::access(path.c_str(), R_OK) != 0) return errno ? errno : EACCES;
  return 0;
}

/// Raises a file's failure: OSError when the file could not be read, ValueError for its contents.
[[noreturn]] void raiseReadError(const std::filesystem::path& path, const arap::Error& error) {
  if (const int e = unreadable(path)) raiseOsError(e, error.message);
  throw py::value_error(error.message);
}

/// Why the destination `path` cannot be written (an errno) when that is the cause; EIO else.
int unwritable(const std::filesystem::path& path) {
  std::error_code ec;
  const auto parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(parent, ec)) return ENOENT;
  if (std::filesystem::is_directory(path, ec)) return EISDIR;
  if (::access(parent.c_str(), W_OK) != 0) return errno ? errno : EACCES;
  return EIO;
}

std::string shapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// An (n, 3) array of finite numbers, converted to float64 (and copied when not C-contiguous).
arap::Positions toPositions(py::handle object, const char* name) {
  DoubleArray a = DoubleArray::ensure(object);
  if (!a) {
    PyErr_Clear();
    throw py::value_error(std::string(name) + " must be an (n, 3) array of numbers");
  }
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + " must be an (n, 3) array, got shape " + shapeOf(a));
  arap::Positions p(a.shape(0), 3);
  std::memcpy(p.data(), a.data(), sizeof(double) * static_cast<std::size_t>(a.size()));
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    if (!p.row(i).allFinite())
      throw py::value_error(std::string(name) + "[" + std::to_string(i) + "] is not finite");
  return p;
}

/// Integer values of an array of integers, converted to int64. An empty sequence is fine.
IndexArray toIndices(py::handle object, const std::string& name) {
  py::array raw = py::array::ensure(object);
  if (!raw) {
    PyErr_Clear();
    throw py::value_error(name + " must be an array of integer vertex indices");
  }
  const char kind = raw.dtype().kind();
  if (raw.size() > 0 && kind != 'i' && kind != 'u')
    throw py::value_error(name + " must hold integers (vertex indices), got dtype " +
                          std::string(py::str(raw.dtype())));
  IndexArray a = IndexArray::ensure(raw);
  if (!a) throw py::error_already_set();
  return a;
}

/// A 1-D list of vertex indices in [0, n).
std::vector<std::uint32_t> toVertexList(py::handle object, const std::string& name, std::size_t n) {
  IndexArray a = toIndices(object, name);
  if (a.size() > 0 && a.ndim() != 1)
    throw py::value_error(name + " must be a 1-D array of vertex indices, got shape " + shapeOf(a));
  std::vector<std::uint32_t> out;
  out.reserve(static_cast<std::size_t>(a.size()));
  const std::int64_t* v = a.data();
  for (py::ssize_t k = 0; k < a.size(); ++k) {
    if (v[k] < 0 || static_cast<std::uint64_t>(v[k]) >= n)
      throw py::value_error(name + "[" + std::to_string(k) + "] = " + std::to_string(v[k]) +
                            " is out of range (the mesh has " + std::to_string(n) + " vertices)");
    out.push_back(static_cast<std::uint32_t>(v[k]));
  }
  return out;
}

/// V (n, 3) and F (m, 3) as a mesh the library accepts: faces, indices in range, finite.
arap::Mesh toMesh(py::handle vertices, py::handle faces) {
  arap::Mesh mesh;
  mesh.positions = toPositions(vertices, "V");
  if (mesh.positions.rows() == 0) throw py::value_error("V has no vertices");
  IndexArray f = toIndices(faces, "F");
  if (f.ndim() != 2 || f.shape(1) != 3)
    throw py::value_error("F must be an (m, 3) array of vertex indices, got shape " + shapeOf(f));
  if (f.shape(0) == 0) throw py::value_error("F has no faces");
  const auto n = static_cast<std::uint64_t>(mesh.positions.rows());
  mesh.triangles.resize(f.shape(0), 3);
  const std::int64_t* idx = f.data();
  for (py::ssize_t k = 0; k < f.size(); ++k) {
    if (idx[k] < 0 || static_cast<std::uint64_t>(idx[k]) >= n)
      throw py::value_error("F[" + std::to_string(k / 3) + ", " + std::to_string(k % 3) +
                            "] = " + std::to_string(idx[k]) + " is out of range (V has " +
                            std::to_string(n) + " vertices)");
    mesh.triangles.data()[k] = static_cast<std::uint32_t>(idx[k]);
  }
  return mesh;
}

/// V (n, 3) and T (t, 4) as a volume mesh: indices in range, its faces the boundary surface.
arap::Mesh toVolume(py::handle vertices, py::handle tets) {
  arap::Positions positions = toPositions(vertices, "V");
  if (positions.rows() == 0) throw py::value_error("V has no vertices");
  IndexArray t = toIndices(tets, "T");
  if (t.ndim() != 2 || t.shape(1) != 4)
    throw py::value_error("T must be a (t, 4) array of vertex indices, got shape " + shapeOf(t));
  if (t.shape(0) == 0) throw py::value_error("T has no tetrahedra");
  const auto n = static_cast<std::uint64_t>(positions.rows());
  arap::Tetrahedra tetrahedra(t.shape(0), 4);
  const std::int64_t* idx = t.data();
  for (py::ssize_t k = 0; k < t.size(); ++k) {
    if (idx[k] < 0 || static_cast<std::uint64_t>(idx[k]) >= n)
      throw py::value_error("T[" + std::to_string(k / 4) + ", " + std::to_string(k % 4) +
                            "] = " + std::to_string(idx[k]) + " is out of range (V has " +
                            std::to_string(n) + " vertices)");
    tetrahedra.data()[k] = static_cast<std::uint32_t>(idx[k]);
  }
  arap::Mesh mesh = arap::makeVolumeMesh(std::move(positions), std::move(tetrahedra));
  if (mesh.faceCount() == 0) throw py::value_error("T has no boundary faces");
  return mesh;
}

py::array_t<double> positionsArray(const arap::Positions& p) {
  py::array_t<double> a({static_cast<py::ssize_t>(p.rows()), py::ssize_t{3}});
  std::memcpy(a.mutable_data(), p.data(), sizeof(double) * static_cast<std::size_t>(p.size()));
  return a;
}

py::array_t<std::int64_t> trianglesArray(const arap::Triangles& t) {
  py::array_t<std::int64_t> a({static_cast<py::ssize_t>(t.rows()), py::ssize_t{3}});
  std::int64_t* out = a.mutable_data();
  for (Eigen::Index k = 0; k < t.size(); ++k) out[k] = t.data()[k];
  return a;
}

py::array_t<std::int64_t> tetrahedraArray(const arap::Tetrahedra& t) {
  py::array_t<std::int64_t> a({static_cast<py::ssize_t>(t.rows()), py::ssize_t{4}});
  std::int64_t* out = a.mutable_data();
  for (Eigen::Index k = 0; k < t.size(); ++k) out[k] = t.data()[k];
  return a;
}

py::array_t<std::int64_t> indexArray(const std::vector<std::uint32_t>& v) {
  py::array_t<std::int64_t> a(static_cast<py::ssize_t>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) a.mutable_data()[k] = v[k];
  return a;
}

Eigen::Vector3d toVector3(py::handle object, const std::string& name) {
  DoubleArray a = DoubleArray::ensure(object);
  if (!a) PyErr_Clear();
  if (!a || a.ndim() != 1 || a.shape(0) != 3) throw py::value_error(name + " must be 3 numbers");
  return {a.at(0), a.at(1), a.at(2)};
}

/// A target: a Transform, a dict (the scenario's {"translate", "rotate": {"axis", "degrees",
/// "pivot"}}, or the same keys flat), or 3 numbers (a translation).
arap::RigidTransform toTransform(py::handle object, const std::string& name) {
  if (py::isinstance<arap::RigidTransform>(object)) return object.cast<arap::RigidTransform>();
  arap::RigidTransform t;
  if (py::isinstance<py::dict>(object)) {
    auto d = py::reinterpret_borrow<py::dict>(object);
    py::dict rotate = d.contains("rotate") ? py::dict(d["rotate"]) : d;
    for (auto item : d) {
      const std::string key = py::str(item.first);
      if (key != "translate" && key != "rotate" && key != "axis" && key != "degrees" &&
          key != "pivot" && key != "vertices")
        throw py::value_error(name + ": unknown key '" + key +
                              "' (translate, rotate, axis, degrees, pivot)");
    }
    if (d.contains("translate")) t.translate = toVector3(d["translate"], name + ".translate");
    if (rotate.contains("axis")) t.axis = toVector3(rotate["axis"], name + ".rotate.axis");
    if (rotate.contains("degrees")) t.degrees = py::float_(rotate["degrees"]);
    if (rotate.contains("pivot")) t.pivot = toVector3(rotate["pivot"], name + ".rotate.pivot");
    return t;
  }
  try {
    t.translate = toVector3(object, name);
  } catch (const py::value_error&) {
    throw py::value_error(name + " must be an arap.Transform, a dict or 3 numbers (a translation)");
  }
  return t;
}

std::vector<arap::RigidTransform> toTargets(py::handle targets, std::size_t groups) {
  std::vector<arap::RigidTransform> out;
  if (targets.is_none()) {
    out.resize(groups);
    return out;
  }
  // One transform alone stands for a single group.
  if (py::isinstance<arap::RigidTransform>(targets) || py::isinstance<py::dict>(targets)) {
    out.push_back(toTransform(targets, "targets[0]"));
    return out;
  }
  if (!py::isinstance<py::sequence>(targets) && !py::isinstance<py::array>(targets))
    throw py::value_error("targets must be a list with one transform per handle group");
  py::sequence seq = py::reinterpret_borrow<py::sequence>(targets);
  for (std::size_t g = 0; g < seq.size(); ++g)
    out.push_back(toTransform(seq[g], "targets[" + std::to_string(g) + "]"));
  return out;
}

arap::WeightType parseWeights(const std::string& name) {
  auto w = arap::parseWeightType(name);
  if (!w) throw py::value_error("unknown weights '" + name + "' (cotan, cotan_clamped or uniform)");
  return *w;
}

arap::EnergyType parseEnergy(const std::string& name) {
  auto e = arap::parseEnergyType(name);
  if (!e)
    throw py::value_error("unknown energy '" + name +
                          "' (spokes, spokes_and_rims, sr_arap or elements)");
  return *e;
}

app::Backend parseBackendName(const std::string& name) {
  auto b = app::parseBackend(name);
  if (!b) throw py::value_error(b.error().message);
  return *b;
}

SolveSettings toSettings(double tolerance, py::object maxIterations, const std::string& accel,
                         int window) {
  SolveSettings s;
  if (!std::isfinite(tolerance) || tolerance < 0)
    throw py::value_error("tolerance must be a finite number >= 0");
  s.tolerance = tolerance;
  if (!maxIterations.is_none()) {
    const long long m = maxIterations.cast<long long>();
    if (m < 0) throw py::value_error("max_iterations must be >= 0 (or None: until converged)");
    s.maxIterations = static_cast<int>(std::min<long long>(m, app::kMaxIterations));
  }
  auto a = arap::parseAcceleration(accel);
  if (!a) throw py::value_error("accel must be 'none', 'anderson' or 'lbfgs'");
  s.acceleration = *a;
  if (window < 1 || window > 50) throw py::value_error("accel_window must be between 1 and 50");
  s.window = window;
  return s;
}

/// Between iterations of a solve: takes the interpreter for a moment to run signal handlers
/// (SIGINT raises KeyboardInterrupt there, in the main thread).
bool checkSignals() {
  py::gil_scoped_acquire gil;
  return PyErr_CheckSignals() != 0;
}

py::dict iterationDict(const arap::IterationStats& it) {
  py::dict d;
  d["energy"] = it.energy;
  d["ms"] = it.ms;
  d["local_ms"] = it.localMs;
  d["global_ms"] = it.globalMs;
  d["accel_ms"] = it.accelMs;
  d["accelerated"] = it.accelerated;
  d["uphill"] = it.uphill;
  d["residual"] = it.residual;
  return d;
}

/// The Python-facing solver: the native one plus the last solve's figures (touched only with
/// the interpreter held, so readers never wait for a solve in progress).
struct PySolver {
  std::unique_ptr<Solver> solver;
  std::shared_ptr<const SolveResult> last;
  SolveSettings lastSettings;

  const SolveResult& result() const {
    if (!last) throw py::value_error("no solve has finished yet");
    return *last;
  }
};

std::unique_ptr<PySolver> makeSolver(py::handle vertices, py::handle faces, py::handle fixed,
                                     py::handle handles, const std::string& energy,
                                     const std::string& weights, double srAlpha, int dimension,
                                     const std::string& backend, const std::string& device,
                                     py::handle tets) {
  if (faces.is_none() == tets.is_none())
    throw py::value_error("give F (a surface) or T (a volume, whose faces are its boundary)");
  SolverSetup setup;
  setup.mesh = tets.is_none() ? toMesh(vertices, faces) : toVolume(vertices, tets);
  setup.energy = parseEnergy(energy);
  setup.weights = parseWeights(weights);
  if (!std::isfinite(srAlpha) || srAlpha < 0)
    throw py::value_error("sr_alpha must be a finite number >= 0");
  setup.srAlpha = srAlpha;
  setup.dimension = dimension;
  if (auto wrong = arap::checkModelOptions(setup.mesh, setup.energy, dimension); !wrong.empty())
    throw py::value_error(wrong);
  setup.backend = parseBackendName(backend);
  setup.device = device;
  const std::size_t n = setup.mesh.vertexCount();
  auto fixedList = toVertexList(fixed, "fixed", n);
  std::vector<std::vector<std::uint32_t>> groups;
  if (!handles.is_none()) {
    py::sequence seq = py::reinterpret_borrow<py::sequence>(handles);
    for (std::size_t g = 0; g < seq.size(); ++g)
      groups.push_back(toVertexList(seq[g], "handles[" + std::to_string(g) + "]", n));
  }
  auto out = std::make_unique<PySolver>();
  {
    py::gil_scoped_release release;
    auto made = Solver::create(std::move(setup));
    if (!made) {
      py::gil_scoped_acquire gil;
      throw std::runtime_error(made.error().message);
    }
    out->solver = std::move(made.value());
    if (auto set = out->solver->setConstraints(std::move(fixedList), std::move(groups)); !set) {
      py::gil_scoped_acquire gil;
      throw py::value_error(set.error().message);
    }
  }
  return out;
}

/// Runs a solve without the interpreter; KeyboardInterrupt when Ctrl+C stopped it.
std::shared_ptr<const SolveResult> runSolve(Solver& solver,
                                            const std::vector<arap::RigidTransform>& targets,
                                            const std::optional<arap::Positions>& initial,
                                            const SolveSettings& settings,
                                            const std::string& context) {
  bool stopped = false;
  std::optional<arap::Result<SolveResult>> outcome;
  {
    py::gil_scoped_release release;
    outcome.emplace(
        solver.solve(targets, initial ? &*initial : nullptr, settings, checkSignals, stopped));
  }
  if (stopped) {
    if (!PyErr_Occurred()) PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  if (!*outcome) throw py::value_error(context + outcome->error().message);
  return std::make_shared<const SolveResult>(std::move(outcome->value()));
}

/// A loaded scenario: the file's contents, the mesh it names, read and checked against it.
struct PyScenario {
  arap::Scenario scenario;
  std::string path;      // the scenario file
  std::string meshRoot;  // where the mesh was looked up first (may be empty)
  std::string meshPath;  // the mesh, as found (see resolveMeshPath)
  arap::Mesh mesh;
};

PyScenario loadScenario(const std::string& path, const std::string& meshRoot) {
  PyScenario out;
  out.path = path;
  out.meshRoot = meshRoot;
  arap::Result<void> problem;
  int fileError = 0;
  {
    py::gil_scoped_release release;
    [&] {
      auto scenario = arap::loadScenario(path);
      if (!scenario) {
        fileError = unreadable(path);
        problem = scenario.error();
        return;
      }
      out.scenario = std::move(*scenario);
      auto meshPath = arap::resolveMeshPath(out.scenario, path, meshRoot);
      if (!meshPath) {
        fileError = ENOENT;
        problem = meshPath.error();
        return;
      }
      out.meshPath = meshPath->string();
      auto mesh = arap::readMesh(*meshPath);
      if (!mesh) {
        fileError = unreadable(*meshPath);
        problem = mesh.error();
        return;
      }
      out.mesh = std::move(*mesh);
      if (auto valid = out.scenario.constraints.validate(out.mesh.vertexCount()); !valid) {
        problem = arap::makeError(path + ": " + valid.error().message);
        return;
      }
      if (auto valid = out.scenario.constraints.validateTargets(out.mesh.positions); !valid)
        problem = arap::makeError(path + ": " + valid.error().message);
    }();
  }
  if (!problem) {
    if (fileError) raiseOsError(fileError, problem.error().message);
    throw py::value_error(problem.error().message);
  }
  return out;
}

/// `arap deform`'s own code path (deformScenario), so that the pose and the report are the
/// CLI's whatever the run does inside. It cannot be stopped part way: Ctrl+C pressed during it
/// raises KeyboardInterrupt when it returns (Solver.solve stops between iterations).
py::tuple deform(const PyScenario& s, double tolerance, py::object maxIterations,
                 const std::string& accel, int window, const std::string& backend,
                 const std::string& device) {
  const SolveSettings settings = toSettings(tolerance, std::move(maxIterations), accel, window);
  app::DeformOptions options;
  options.scenarioPath = s.path;
  options.meshRoot = s.meshRoot;
  options.iterations = settings.maxIterations;
  options.tolerance = settings.tolerance;
  options.acceleration = settings.acceleration;
  options.accelWindow = settings.window;
  options.backend = parseBackendName(backend);
  options.deviceName = device;
  options.progress = false;
  std::optional<arap::Result<app::DeformResult>> result;
  {
    py::gil_scoped_release release;
    result.emplace(app::deformScenario(options));
  }
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  if (!*result) {
    const std::string& message = result->error().message;
    // The files were read once already (load_scenario); one that went away since is a file
    // problem, anything else bad input.
    if (const int e = unreadable(s.path)) raiseOsError(e, message);
    if (const int e = unreadable(s.meshPath)) raiseOsError(e, message);
    if (message.find("no Vulkan") != std::string::npos ||
        message.find("Vulkan support") != std::string::npos)
      throw std::runtime_error(message);
    throw py::value_error(message);
  }
  app::DeformResult& r = result->value();
  // As `arap deform`: a result that is not finite is bad input.
  if (!r.deformed.allFinite() || !std::isfinite(r.energy))
    throw py::value_error(s.path +
                          ": the deformation did not stay finite (coordinates or targets too "
                          "large for double precision)");
  const std::string report = app::reportJson(app::reportOf(r));
  return py::make_tuple(positionsArray(r.deformed), report);
}

}  // namespace

}  // namespace pyarap

PYBIND11_MODULE(_arap, m) {
  using namespace pyarap;
  m.doc() = "Native part of the arap package: ARAP deformation on numpy arrays.";

  py::class_<arap::RigidTransform>(m, "Transform", R"doc(
A rigid motion p -> R(axis, degrees) (p - pivot) + pivot + translate, as a scenario's handle
gives it (right-handed; the axis is normalised on use).)doc")
      .def(py::init([](py::handle translate, py::handle axis, double degrees, py::handle pivot) {
             arap::RigidTransform t;
             t.translate = toVector3(translate, "translate");
             t.axis = toVector3(axis, "axis");
             t.degrees = degrees;
             t.pivot = toVector3(pivot, "pivot");
             return t;
           }),
           py::arg("translate") = py::make_tuple(0.0, 0.0, 0.0),
           py::arg("axis") = py::make_tuple(0.0, 0.0, 1.0), py::arg("degrees") = 0.0,
           py::arg("pivot") = py::make_tuple(0.0, 0.0, 0.0))
      .def_property(
          "translate",
          [](const arap::RigidTransform& t) {
            return py::make_tuple(t.translate.x(), t.translate.y(), t.translate.z());
          },
          [](arap::RigidTransform& t, py::handle v) { t.translate = toVector3(v, "translate"); },
          "Translation (3 floats).")
      .def_property(
          "axis",
          [](const arap::RigidTransform& t) {
            return py::make_tuple(t.axis.x(), t.axis.y(), t.axis.z());
          },
          [](arap::RigidTransform& t, py::handle v) { t.axis = toVector3(v, "axis"); },
          "Rotation axis (3 floats, not zero when degrees is not 0).")
      .def_readwrite("degrees", &arap::RigidTransform::degrees, "Rotation angle in degrees.")
      .def_property(
          "pivot",
          [](const arap::RigidTransform& t) {
            return py::make_tuple(t.pivot.x(), t.pivot.y(), t.pivot.z());
          },
          [](arap::RigidTransform& t, py::handle v) { t.pivot = toVector3(v, "pivot"); },
          "Point the rotation turns about (3 floats).")
      .def(
          "apply",
          [](const arap::RigidTransform& t, py::handle points) {
            arap::Positions p = toPositions(points, "points");
            for (Eigen::Index i = 0; i < p.rows(); ++i)
              p.row(i) = t.apply(p.row(i).transpose()).transpose();
            return positionsArray(p);
          },
          py::arg("points"), "The transform of an (n, 3) array of points, as a new array.")
      .def("__repr__", [](const arap::RigidTransform& t) {
        return "Transform(translate=(" + std::to_string(t.translate.x()) + ", " +
               std::to_string(t.translate.y()) + ", " + std::to_string(t.translate.z()) +
               "), axis=(" + std::to_string(t.axis.x()) + ", " + std::to_string(t.axis.y()) + ", " +
               std::to_string(t.axis.z()) + "), degrees=" + std::to_string(t.degrees) +
               ", pivot=(" + std::to_string(t.pivot.x()) + ", " + std::to_string(t.pivot.y()) +
               ", " + std::to_string(t.pivot.z()) + "))";
      });

  m.def(
      "read_mesh",
      [](const std::string& path) {
        std::optional<arap::Result<arap::Mesh>> mesh;
        {
          py::gil_scoped_release release;
          mesh.emplace(arap::readMesh(path));
        }
        if (!*mesh) raiseReadError(path, mesh->error());
        return py::make_tuple(positionsArray((*mesh)->positions),
                              trianglesArray((*mesh)->triangles));
      },
      py::arg("path"), "Reads a mesh; see arap.read_mesh.");

  m.def(
      "read_volume",
      [](const std::string& path) {
        std::optional<arap::Result<arap::Mesh>> mesh;
        {
          py::gil_scoped_release release;
          mesh.emplace(arap::readMesh(path));
        }
        if (!*mesh) raiseReadError(path, mesh->error());
        if (!(*mesh)->isVolume())
          throw py::value_error(path + ": a surface mesh, with no tetrahedra (see read_mesh)");
        return py::make_tuple(positionsArray((*mesh)->positions),
                              tetrahedraArray((*mesh)->tetrahedra),
                              trianglesArray((*mesh)->triangles));
      },
      py::arg("path"), "Reads a tetrahedral mesh; see arap.read_volume.");

  m.def(
      "write_mesh",
      [](const std::string& path, py::handle vertices, py::object faces, py::object tets) {
        if (faces.is_none() == tets.is_none())
          throw py::value_error("give F (a surface) or T (a volume, whose faces are its boundary)");
        const arap::Mesh mesh = tets.is_none() ? toMesh(vertices, faces) : toVolume(vertices, tets);
        const std::string ext = arap::lowerExtension(path);
        if (ext != ".obj" && ext != ".ply" && ext != ".mesh" && ext != ".msh" && ext != ".node" &&
            ext != ".ele")
          throw py::value_error(path +
                                ": cannot write this format (expected .obj, .ply, .mesh, .msh, "
                                ".node or .ele)");
        if ((ext == ".node" || ext == ".ele") && !mesh.isVolume())
          throw py::value_error(path + ": TetGen files hold tetrahedra: give T");
        std::optional<arap::Result<void>> written;
        {
          py::gil_scoped_release release;
          written.emplace(arap::writeMesh(path, mesh));
        }
        if (!*written) raiseOsError(unwritable(path), written->error().message);
      },
      py::arg("path"), py::arg("V"), py::arg("F") = py::none(), py::arg("T") = py::none(),
      "Writes a mesh; see arap.write_mesh.");

  py::class_<PyScenario>(m, "Scenario", R"doc(
A scenario file, loaded with arap.load_scenario: its mesh read and its indices checked.)doc")
      .def_property_readonly(
          "name", [](const PyScenario& s) { return s.scenario.name; }, "The scenario's name.")
      .def_property_readonly(
          "path", [](const PyScenario& s) { return s.path; }, "The scenario file.")
      .def_property_readonly(
          "mesh_path", [](const PyScenario& s) { return s.meshPath; }, "The mesh file, as found.")
      .def_property_readonly(
          "energy",
          [](const PyScenario& s) { return std::string(arap::toString(s.scenario.energy)); },
          "spokes, spokes_and_rims or sr_arap.")
      .def_property_readonly(
          "weights",
          [](const PyScenario& s) { return std::string(arap::toString(s.scenario.weights)); },
          "cotan, cotan_clamped or uniform.")
      .def_property_readonly(
          "sr_alpha", [](const PyScenario& s) { return s.scenario.srAlpha; },
          "sr_arap's smoothing weight.")
      .def_property_readonly(
          "dimension",
          [](const PyScenario& s) {
            auto d = arap::resolveDimension(s.scenario, s.mesh);
            return d ? *d : 3;
          },
          "2 for a planar scenario (solved in its plane), else 3, as `arap deform` decides.")
      .def_property_readonly(
          "V", [](const PyScenario& s) { return positionsArray(s.mesh.positions); },
          "Rest positions, (n, 3) float64 (a new array each time).")
      .def_property_readonly(
          "F", [](const PyScenario& s) { return trianglesArray(s.mesh.triangles); },
          "Triangles, (m, 3) int64 (a volume's boundary surface; a new array each time).")
      .def_property_readonly(
          "T", [](const PyScenario& s) { return tetrahedraArray(s.mesh.tetrahedra); },
          "Tetrahedra, (t, 4) int64; (0, 4) for a surface (a new array each time).")
      .def_property_readonly(
          "fixed", [](const PyScenario& s) { return indexArray(s.scenario.constraints.fixed); },
          "Fixed vertex indices (int64).")
      .def_property_readonly(
          "handles",
          [](const PyScenario& s) {
            py::list out;
            for (const auto& h : s.scenario.constraints.handles) out.append(indexArray(h.vertices));
            return out;
          },
          "Each handle group's vertex indices (int64 arrays).")
      .def_property_readonly(
          "targets",
          [](const PyScenario& s) {
            py::list out;
            for (const auto& h : s.scenario.constraints.handles) out.append(h.transform);
            return out;
          },
          "Each handle group's Transform.")
      .def("__repr__", [](const PyScenario& s) {
        return "<arap.Scenario '" + s.scenario.name + "': " + std::to_string(s.mesh.vertexCount()) +
               " vertices, " + std::to_string(s.scenario.constraints.handles.size()) +
               " handle groups>";
      });

  m.def("load_scenario", &loadScenario, py::arg("path"), py::arg("mesh_root") = "",
        "Loads a scenario; see arap.load_scenario.");

  m.def("deform", &deform, py::arg("scenario"), py::arg("tolerance") = arap::kDefaultTolerance,
        py::arg("max_iterations") = py::none(), py::arg("accel") = "lbfgs",
        py::arg("accel_window") = 5, py::arg("backend") = "auto", py::arg("device") = "",
        "Deforms a loaded scenario; returns (pose, report JSON text). See arap.deform.");

  py::class_<PySolver>(m, "Solver", R"doc(
An ARAP solver for one mesh: factors once per constrained set, solves many times.

Solver(V, F=None, fixed=(), handles=(), energy="spokes", weights="cotan", sr_alpha=0.02,
       dimension=3, backend="auto", device="", T=None)

V: (n, 3) rest positions; F: (m, 3) triangles (vertex indices), or T: (t, 4) tetrahedra for a
volume (energy elements or spokes; its boundary faces are drawn); fixed: indices of vertices that
stay at rest; handles: a list of index arrays, one per handle group, each moved rigidly by its
target in solve(). energy: spokes | spokes_and_rims | sr_arap | elements; dimension: 3, or 2
for a mesh in a plane z = c solved in that plane (rotations about z; targets should keep z);
weights: cotan | cotan_clamped |
uniform; backend: cpu | gpu | auto (the local step; auto takes the GPU on a real GPU).)doc")
      .def(py::init(&makeSolver), py::arg("V"), py::arg("F") = py::none(),
           py::arg("fixed") = py::tuple(), py::arg("handles") = py::tuple(),
           py::arg("energy") = "spokes", py::arg("weights") = "cotan",
           py::arg("sr_alpha") = arap::kDefaultSrAlpha, py::arg("dimension") = 3,
           py::arg("backend") = "auto", py::arg("device") = "", py::arg("T") = py::none())
      .def(
          "set_constraints",
          [](PySolver& self, py::handle fixed, py::handle handles) {
            const std::size_t n = self.solver->model().rest.vertexCount();
            auto fixedList = toVertexList(fixed, "fixed", n);
            std::vector<std::vector<std::uint32_t>> groups;
            py::sequence seq = py::reinterpret_borrow<py::sequence>(handles);
            for (std::size_t g = 0; g < seq.size(); ++g)
              groups.push_back(toVertexList(seq[g], "handles[" + std::to_string(g) + "]", n));
            arap::Result<void> set;
            {
              py::gil_scoped_release release;
              set = self.solver->setConstraints(std::move(fixedList), std::move(groups));
            }
            if (!set) throw py::value_error(set.error().message);
          },
          py::arg("fixed"), py::arg("handles") = py::tuple(),
          "Changes the fixed vertices and handle groups. The next solve refactors only when the "
          "set of constrained vertices changed.")
      .def(
          "solve",
          [](PySolver& self, py::handle targets, py::handle initial, double tolerance,
             py::object maxIterations, const std::string& accel, int window) {
            const SolveSettings settings =
                toSettings(tolerance, std::move(maxIterations), accel, window);
            const auto transforms = toTargets(targets, self.solver->groupCount());
            std::optional<arap::Positions> start;
            if (!initial.is_none()) {
              start = toPositions(initial, "initial");
              const auto n = static_cast<Eigen::Index>(self.solver->model().rest.vertexCount());
              if (start->rows() != n)
                throw py::value_error("initial must have " + std::to_string(n) +
                                      " rows (one per vertex), got " +
                                      std::to_string(start->rows()));
            }
            self.last = runSolve(*self.solver, transforms, start, settings, "");
            self.lastSettings = settings;
            return positionsArray(self.last->pose);
          },
          py::arg("targets") = py::none(), py::arg("initial") = py::none(),
          py::arg("tolerance") = arap::kDefaultTolerance, py::arg("max_iterations") = py::none(),
          py::arg("accel") = "lbfgs", py::arg("accel_window") = 5,
          "Solves for targets (one Transform, dict or translation per handle group); returns the "
          "pose, (n, 3) float64.")
      .def_property_readonly(
          "pose", [](const PySolver& s) { return positionsArray(s.result().pose); },
          "The last solve's pose (a new array).")
      .def_property_readonly(
          "energy", [](const PySolver& s) { return s.result().energy; },
          "The last solve's final energy.")
      .def_property_readonly(
          "iterations", [](const PySolver& s) { return s.result().iterations.size(); },
          "Iterations the last solve ran.")
      .def_property_readonly(
          "converged", [](const PySolver& s) { return s.result().converged; },
          "Whether the last solve met the tolerance.")
      .def_property_readonly(
          "history",
          [](const PySolver& s) {
            py::list out;
            for (const auto& it : s.result().iterations) out.append(iterationDict(it));
            return out;
          },
          "Per-iteration figures of the last solve (the report's iterations).")
      .def_property_readonly(
          "timings",
          [](const PySolver& s) {
            const SolveResult& r = s.result();
            double local = 0, global = 0, accelMs = 0;
            for (const auto& it : r.iterations) {
              local += it.localMs;
              global += it.globalMs;
              accelMs += it.accelMs;
            }
            py::dict d;
            d["refactorized"] = r.refactored;
            d["factorize_ms"] = r.factorizeMs;
            d["solve_ms"] = r.solveMs;
            d["local_ms"] = local;
            d["global_ms"] = global;
            d["accel_ms"] = accelMs;
            return d;
          },
          "Milliseconds of the last solve: factorize_ms (0 unless refactorized), local_ms, "
          "global_ms and accel_ms summed over its iterations, and solve_ms, the whole call.")
      .def_property_readonly(
          "backend", [](const PySolver& s) { return s.result().backend; },
          "The local step that ended the last solve: cpu or gpu.")
      .def_property_readonly(
          "backend_fallback", [](const PySolver& s) { return s.result().fallback; },
          "Why the GPU step gave way to the CPU during the last solve, or ''.")
      .def_property_readonly(
          "backend_reason", [](const PySolver& s) { return s.solver->backendReason(); },
          "Why backend='auto' took the CPU step, or ''.")
      .def_property_readonly(
          "factorizations", [](const PySolver& s) { return s.solver->factorizations(); },
          py::call_guard<py::gil_scoped_release>(), "Factorizations so far.")
      .def_property_readonly(
          "free_vertices", [](const PySolver& s) { return s.solver->freeVertices(); },
          py::call_guard<py::gil_scoped_release>(), "Free vertices of the factored system.")
      .def_property_readonly(
          "solver", [](const PySolver& s) { return s.solver->solverName(); },
          py::call_guard<py::gil_scoped_release>(), "The sparse Cholesky factoring the system.")
      .def_property_readonly(
          "ordering", [](const PySolver& s) { return s.solver->orderingName(); },
          py::call_guard<py::gil_scoped_release>(), "The fill-reducing ordering.")
      .def(
          "_report_json",
          [](const PySolver& s, const std::string& name, const std::string& mesh) {
            return app::reportJson(s.solver->report(s.result(), s.lastSettings, name, mesh));
          },
          py::arg("scenario") = "", py::arg("mesh") = "",
          "The last solve's report as JSON text, with the fields of `arap deform --report`.");

  m.def(
      "render",
      [](py::handle vertices, py::handle faces, const std::string& path, std::uint32_t width,
         std::uint32_t height, py::handle rest, py::handle fixed, py::handle handles, bool showRest,
         const std::string& device) {
        RenderRequest request;
        request.rest = toMesh(vertices, faces);
        request.pose = request.rest.positions;
        const std::size_t n = request.rest.vertexCount();
        if (!rest.is_none()) {
          request.rest.positions = toPositions(rest, "rest");
          if (request.rest.positions.rows() != request.pose.rows())
            throw py::value_error("rest must have as many rows as V");
        }
        request.flags.assign(n, 0);
        if (!fixed.is_none())
          for (auto v : toVertexList(fixed, "fixed", n)) request.flags[v] = 1;
        if (!handles.is_none()) {
          py::sequence seq = py::reinterpret_borrow<py::sequence>(handles);
          for (std::size_t g = 0; g < seq.size(); ++g)
            for (auto v : toVertexList(seq[g], "handles[" + std::to_string(g) + "]", n))
              request.flags[v] = 2;
        }
        request.width = width;
        request.height = height;
        request.showRest = showRest;
        request.device = device;
        RenderFailure failure = RenderFailure::None;
        std::optional<arap::Result<void>> done;
        {
          py::gil_scoped_release release;
          done.emplace(renderPng(request, path, failure));
        }
        if (*done) return;
        if (failure == RenderFailure::BadInput) throw py::value_error(done->error().message);
        if (failure == RenderFailure::File) raiseOsError(unwritable(path), done->error().message);
        throw std::runtime_error(done->error().message);
      },
      py::arg("V"), py::arg("F"), py::arg("path"), py::arg("width") = 1280, py::arg("height") = 800,
      py::arg("rest") = py::none(), py::arg("fixed") = py::none(), py::arg("handles") = py::none(),
      py::arg("show_rest") = false, py::arg("device") = "", "Renders a PNG; see arap.render.");
}
