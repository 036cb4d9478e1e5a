// `arap tetrahedralize SURFACE -o OUT [--max-volume V] [--tool tetgen|gmsh]`: fills a closed
// surface with tetrahedra by running TetGen or Gmsh as a separate program. They are run, never
// linked: TetGen is AGPL and Gmsh GPL, which linking would extend to this tool. Each runs in a
// temporary folder; its output is read back with our own readers and written atomically in any
// volume format (or as its boundary surface in a surface format).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "arap/file_io.hpp"
#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/volume.hpp"
#include "commands.hpp"

extern char** environ;

namespace app {
namespace {

namespace fs = std::filesystem;

struct TetrahedralizeArgs {
  std::string surface;
  std::string output;
  double maxVolume = 0;  // 0: the tool's default
  std::string tool = "auto";
};

std::string shortest(double value) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof text, value).ptr);
}

// The program `name` on PATH, as a path that can be run.
std::optional<fs::path> findProgram(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::istringstream folders(path ? path : "");
  std::string folder;
  while (std::getline(folders, folder, ':')) {
    const fs::path candidate = fs::path(folder.empty() ? "." : folder) / name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  return std::nullopt;
}

// A folder of our own under the system's temporary folder, removed with the object.
class ScratchFolder {
 public:
  static arap::Result<std::unique_ptr<ScratchFolder>> make() {
    std::string pattern = (fs::temp_directory_path() / "arap-tetrahedralize-XXXXXX").string();
    if (!::mkdtemp(pattern.data()))
      return arap::makeError("cannot make a temporary folder in " +
                             fs::temp_directory_path().string());
    return std::unique_ptr<ScratchFolder>(new ScratchFolder(pattern));
  }
  ~ScratchFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const char* name) const { return path_ / name; }

 private:
  explicit ScratchFolder(fs::path path) : path_(std::move(path)) {}
  fs::path path_;
};

// The last lines a failed tool printed, as one line.
std::string tail(const fs::path& log) {
  std::ifstream in(log);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  constexpr std::size_t kShown = 4;
  std::string out;
  for (std::size_t i = lines.size() > kShown ? lines.size() - kShown : 0; i < lines.size(); ++i)
    out += (out.empty() ? "" : " | ") + lines[i];
  return out.empty() ? "no output" : out;
}

// Runs `argv` with stdout and stderr into `log`; an error names the tool and what it printed.
arap::Result<void> run(const fs::path& program, const std::vector<std::string>& args,
                       const fs::path& log) {
  std::vector<char*> argv;
  std::string name = program.filename().string();
  argv.push_back(name.data());
  std::vector<std::string> copies = args;
  for (std::string& a : copies) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0)
    return arap::makeError("cannot run " + program.string() + " (" + std::strerror(spawned) + ")");
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return arap::makeError("lost " + name + " (" + std::strerror(errno) + ")");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return {};
  const std::string how = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                            : "signal " + std::to_string(WTERMSIG(status));
  return arap::makeError(name + " failed (" + how + "): " + tail(log));
}

// TetGen's own surface format: points numbered from 0, one facet per triangle, no holes or
// regions.
std::string formatSmesh(const arap::Mesh& mesh) {
  std::string out = std::to_string(mesh.vertexCount()) + " 3 0 0\n";
  for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v)
    out += std::to_string(v) + ' ' + shortest(mesh.positions(v, 0)) + ' ' +
           shortest(mesh.positions(v, 1)) + ' ' + shortest(mesh.positions(v, 2)) + '\n';
  out += std::to_string(mesh.faceCount()) + " 0\n";
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f)
    out += "3 " + std::to_string(mesh.triangles(f, 0)) + ' ' +
           std::to_string(mesh.triangles(f, 1)) + ' ' + std::to_string(mesh.triangles(f, 2)) + '\n';
  return out + "0\n0\n";
}

arap::Result<arap::Mesh> runTetgen(const fs::path& program, const arap::Mesh& surface,
                                   double maxVolume, const ScratchFolder& scratch) {
  const fs::path input = scratch / "surface.smesh";
  if (auto w = arap::writeFileAtomically(input, formatSmesh(surface)); !w) return w.error();
  // -p: fill the surface; -q: bound the radius-edge ratio (quality); -a: the volume bound.
  std::string switches = "-pqQ";
  if (maxVolume > 0) switches += "a" + shortest(maxVolume);
  if (auto r = run(program, {switches, input.string()}, scratch / "log.txt"); !r) return r.error();
  return arap::readMesh(scratch / "surface.1.ele");
}

std::string formatAsciiStl(const arap::Mesh& mesh) {
  std::string out = "solid surface\n";
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
    out += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto v = static_cast<Eigen::Index>(mesh.triangles(f, k));
      out += "vertex " + shortest(mesh.positions(v, 0)) + ' ' + shortest(mesh.positions(v, 1)) +
             ' ' + shortest(mesh.positions(v, 2)) + '\n';
    }
    out += "endloop\nendfacet\n";
  }
  return out + "endsolid surface\n";
}

arap::Result<arap::Mesh> runGmsh(const fs::path& program, const arap::Mesh& surface,
                                 double maxVolume, const ScratchFolder& scratch) {
  const fs::path stl = scratch / "surface.stl";
  const fs::path geo = scratch / "volume.geo";
  const fs::path out = scratch / "volume.msh";
  // The surface's triangles are kept as the boundary; the volume inside them is meshed.
  std::string script =
      "Merge \"" + stl.string() + "\";\nSurface Loop(1) = {1};\nVolume(1) = {1};\n";
  if (maxVolume > 0) {
    // The edge of a regular tetrahedron of that volume: V = h³ / (6√2).
    script += "Mesh.MeshSizeMax = " + shortest(std::cbrt(6.0 * std::sqrt(2.0) * maxVolume)) + ";\n";
  }
  if (auto w = arap::writeFilesAtomically({{stl, formatAsciiStl(surface)}, {geo, script}}); !w)
    return w.error();
  if (auto r = run(program, {"-3", "-format", "msh41", "-v", "2", "-o", out.string(), geo.string()},
                   scratch / "log.txt");
      !r)
    return r.error();
  return arap::readMesh(out);
}

// The volume with the surface's vertices first, in the surface's order and at its exact
// positions, then the vertices the tool added: so a scenario's vertex indices on the surface
// mean the same vertices on the volume. TetGen keeps that order; Gmsh renumbers the vertices it
// merges from the STL and may round them in the last bit, so each is matched to the volume
// vertex within 1e-9 of the diagonal (a grid of cells that size, searched in the 27 around it).
// A surface vertex on no triangle, which neither tool keeps, stays where it was, in no
// tetrahedron; two at one position that the tool merged are refused.
arap::Result<arap::Mesh> keepSurfaceOrder(const arap::Mesh& surface, arap::Mesh volume,
                                          const std::string& tool) {
  const double cell = 1e-9 * std::max(arap::boundingBoxDiagonal(surface.positions), 1e-300);
  using Key = std::array<std::int64_t, 3>;
  const auto key = [&](const Eigen::Vector3d& p) {
    return Key{std::int64_t(std::floor(p.x() / cell)), std::int64_t(std::floor(p.y() / cell)),
               std::int64_t(std::floor(p.z() / cell))};
  };
  std::map<Key, std::vector<Eigen::Index>> grid;
  for (Eigen::Index v = 0; v < volume.positions.rows(); ++v)
    grid[key(volume.positions.row(v).transpose())].push_back(v);

  const Eigen::Index n = volume.positions.rows();
  std::vector<bool> onTriangle(surface.vertexCount(), false);
  for (std::uint32_t v : surface.triangles.reshaped()) onTriangle[v] = true;
  std::vector<Eigen::Index> order;  // new index -> the volume's index, or −1: kept isolated
  std::vector<Eigen::Index> takenBy(static_cast<std::size_t>(n), -1);  // the surface vertex
  for (Eigen::Index s = 0; s < surface.positions.rows(); ++s) {
    const Eigen::Vector3d p = surface.positions.row(s).transpose();
    const Key k = key(p);
    Eigen::Index best = -1, twin = -1;
    double bestDistance = cell;
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto found = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (found == grid.end()) continue;
          for (Eigen::Index v : found->second) {
            const double d = (volume.positions.row(v).transpose() - p).norm();
            if (d > cell) continue;
            if (takenBy[std::size_t(v)] >= 0)
              twin = takenBy[std::size_t(v)];
            else if (d <= bestDistance)
              best = v, bestDistance = d;
          }
        }
    if (best < 0 && !onTriangle[std::size_t(s)]) {
      order.push_back(-1);  // on no triangle, so in no tetrahedron: kept, isolated, in place
      continue;
    }
    if (best < 0 && twin >= 0)
      return arap::makeError("surface vertices " + std::to_string(twin) + " and " +
                             std::to_string(s) + " are at the same position, and " + tool +
                             " made them one: weld duplicate vertices first");
    if (best < 0)
      return arap::makeError(tool + " left out or moved surface vertex " + std::to_string(s));
    takenBy[std::size_t(best)] = s;
    order.push_back(best);
  }
  for (Eigen::Index v = 0; v < n; ++v)
    if (takenBy[std::size_t(v)] < 0) order.push_back(v);

  const auto total = static_cast<Eigen::Index>(order.size());
  std::vector<std::uint32_t> renumber(static_cast<std::size_t>(n));
  arap::Positions positions(total, 3);
  for (Eigen::Index i = 0; i < total; ++i) {
    const Eigen::Index from = order[std::size_t(i)];
    if (from >= 0) renumber[std::size_t(from)] = std::uint32_t(i);
    if (i < surface.positions.rows())
      positions.row(i) = surface.positions.row(i);
    else
      positions.row(i) = volume.positions.row(from);
  }
  for (auto& index : volume.tetrahedra.reshaped()) index = renumber[index];
  return arap::makeVolumeMesh(std::move(positions), std::move(volume.tetrahedra));
}

int runTetrahedralize(const TetrahedralizeArgs& args) {
  if (args.tool != "auto" && args.tool != "tetgen" && args.tool != "gmsh")
    return badInput("--tool " + args.tool + ": expected tetgen or gmsh");
  if (!(args.maxVolume >= 0) || !std::isfinite(args.maxVolume))
    return badInput("--max-volume: expected a positive volume");
  // The output's format is checked before the tool runs, not after.
  if (auto probe = arap::formatMeshFiles(args.output, arap::makeTetBar(1, 1, 1)); !probe)
    return badInput(probe.error().message);
  if (auto ok = arap::checkDestination(args.output); !ok) return badInput(ok.error().message);

  std::optional<fs::path> program;
  std::string tool = args.tool;
  for (const char* name : {"tetgen", "gmsh"}) {
    if (args.tool != "auto" && args.tool != name) continue;
    program = findProgram(name);
    if (program) {
      tool = name;
      break;
    }
  }
  if (!program)
    return badInput(args.tool == "auto"
                        ? "neither tetgen nor gmsh is on PATH: install one (Debian: apt-get "
                          "install tetgen, or apt-get install gmsh)"
                        : args.tool + " is not on PATH: install it (Debian: apt-get install " +
                              args.tool + ")");

  arap::Result<arap::Mesh> surface = arap::readMesh(args.surface);
  if (!surface) return badInput(surface.error().message);
  auto scratch = ScratchFolder::make();
  if (!scratch) return internalFailure(scratch.error().message);
  arap::Result<arap::Mesh> volume = tool == "tetgen"
                                        ? runTetgen(*program, *surface, args.maxVolume, **scratch)
                                        : runGmsh(*program, *surface, args.maxVolume, **scratch);
  if (!volume) return badInput(args.surface + ": " + volume.error().message);
  if (!volume->isVolume()) return badInput(args.surface + ": " + tool + " made no tetrahedra");
  volume = keepSurfaceOrder(*surface, std::move(*volume), tool);
  if (!volume) return badInput(args.surface + ": " + volume.error().message);
  if (auto w = arap::writeMesh(args.output, *volume); !w) return badInput(w.error().message);
  std::fprintf(stderr, "%s: %zu vertices (%zu on the input surface), %zu tetrahedra, %s\n",
               printable(args.output).c_str(), volume->vertexCount(), surface->vertexCount(),
               volume->tetCount(), tool.c_str());
  return 0;
}

}  // namespace

void registerTetrahedralize(CLI::App& app, CommandRunner& runner) {
  auto args = std::make_shared<TetrahedralizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tetrahedralize", "Fill a closed surface with tetrahedra (runs tetgen or gmsh if installed)");
  cmd->add_option("surface", args->surface, "closed surface mesh (.obj, .ply, .off, .stl, ...)")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "volume mesh to write (.mesh, .node/.ele or .msh; .obj/.ply: its boundary)")
      ->required();
  cmd->add_option(
      "--max-volume", args->maxVolume,
      "largest tetrahedron volume (default: none; gmsh: an interior edge length from it)");
  cmd->add_option("--tool", args->tool, "tetgen, gmsh, or auto (default: tetgen if installed)");
  cmd->callback([args, &runner] { runner.run = [args] { return runTetrahedralize(*args); }; });
}

}  // namespace app
