// Writes the seed corpora: `fuzz_make_seeds OUT REPO SHARED` fills OUT/<target>/ from the small
// shared meshes and scenarios, the repository's own assets and replay scripts, and meshes made
// here in every format the readers take (PLY ASCII and binary in both byte orders, OFF, ASCII
// and binary STL). Seeds are kept small: libFuzzer mutates small inputs much faster.
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"

namespace {

namespace fs = std::filesystem;

constexpr std::uintmax_t kMaxSeedBytes = 24 * 1024;

void write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

void copySmall(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (fs::is_regular_file(from, ec) && fs::file_size(from, ec) <= kMaxSeedBytes)
    fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
}

template <class T>
void put(std::string& out, T value, bool bigEndian) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (bigEndian != (std::endian::native == std::endian::big))
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  out.append(bytes, sizeof(T));
}

// Binary PLY with an extra property and element, floats or doubles, in either byte order.
std::string binaryPly(const arap::Mesh& m, bool bigEndian, bool doubles) {
  const char* type = doubles ? "double" : "float";
  std::string out = "ply\nformat ";
  out += bigEndian ? "binary_big_endian" : "binary_little_endian";
  out += " 1.0\ncomment seed\nelement vertex " + std::to_string(m.vertexCount()) + "\n";
  for (const char* axis : {"x", "y", "z"})
    out += std::string("property ") + type + " " + axis + "\n";
  out += "property uchar red\nelement face " + std::to_string(m.faceCount()) +
         "\nproperty list uchar int vertex_indices\nelement extra 1\nproperty short s\n"
         "end_header\n";
  for (Eigen::Index v = 0; v < m.positions.rows(); ++v) {
    for (int a = 0; a < 3; ++a) {
      if (doubles)
        put(out, m.positions(v, a), bigEndian);
      else
        put(out, static_cast<float>(m.positions(v, a)), bigEndian);
    }
    put(out, std::uint8_t{200}, bigEndian);
  }
  for (Eigen::Index f = 0; f < m.triangles.rows(); ++f) {
    put(out, std::uint8_t{3}, bigEndian);
    for (int c = 0; c < 3; ++c) put(out, static_cast<std::int32_t>(m.triangles(f, c)), bigEndian);
  }
  put(out, std::int16_t{-7}, bigEndian);
  return out;
}

std::string off(const arap::Mesh& m) {
  std::string out = "OFF\n# seed\n" + std::to_string(m.vertexCount()) + " " +
                    std::to_string(m.faceCount()) + " 0\n";
  for (Eigen::Index v = 0; v < m.positions.rows(); ++v)
    out += std::to_string(m.positions(v, 0)) + " " + std::to_string(m.positions(v, 1)) + " " +
           std::to_string(m.positions(v, 2)) + "\n";
  for (Eigen::Index f = 0; f < m.triangles.rows(); ++f)
    out += "3 " + std::to_string(m.triangles(f, 0)) + " " + std::to_string(m.triangles(f, 1)) +
           " " + std::to_string(m.triangles(f, 2)) + "\n";
  return out;
}

std::string asciiStl(const arap::Mesh& m) {
  std::string out = "solid seed\n";
  for (Eigen::Index f = 0; f < m.triangles.rows(); ++f) {
    out += " facet normal 0 0 1\n  outer loop\n";
    for (int c = 0; c < 3; ++c) {
      const auto v = m.triangles(f, c);
      out += "   vertex " + std::to_string(m.positions(v, 0)) + " " +
             std::to_string(m.positions(v, 1)) + " " + std::to_string(m.positions(v, 2)) + "\n";
    }
    out += "  endloop\n endfacet\n";
  }
  return out + "endsolid seed\n";
}

std::string binaryStl(const arap::Mesh& m) {
  std::string out(80, ' ');
  put(out, static_cast<std::uint32_t>(m.faceCount()), false);
  for (Eigen::Index f = 0; f < m.triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) put(out, 0.0f, false);  // normal
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a)
        put(out, static_cast<float>(m.positions(m.triangles(f, c), a)), false);
    put(out, std::uint16_t{0}, false);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT REPO SHARED\n");
    return 2;
  }
  const fs::path out = argv[1], repo = argv[2], shared = argv[3];
  for (const char* target :
       {"obj", "ply", "off", "stl", "medit", "gmsh", "tetgen", "scenario", "script"})
    fs::create_directories(out / target);

  std::vector<std::pair<std::string, arap::Mesh>> meshes = {{"tube", arap::makeTube(6, 4)}};
  std::error_code ec;
  if (fs::is_directory(shared / "meshes", ec)) {
    for (const auto& entry : fs::directory_iterator(shared / "meshes")) {
      if (entry.path().extension() != ".obj") continue;
      copySmall(entry.path(), out / "obj" / entry.path().filename());
      if (fs::file_size(entry.path(), ec) > kMaxSeedBytes / 2) continue;
      if (auto mesh = arap::readMesh(entry.path()))
        meshes.emplace_back(entry.path().stem().string(), std::move(*mesh));
    }
  }
  for (const auto& [name, mesh] : meshes) {
    write(out / "obj" / (name + ".obj"), *arap::formatMesh(name + ".obj", mesh));
    write(out / "ply" / (name + "_ascii.ply"), *arap::formatMesh(name + ".ply", mesh));
    write(out / "ply" / (name + "_le_float.ply"), binaryPly(mesh, false, false));
    write(out / "ply" / (name + "_be_double.ply"), binaryPly(mesh, true, true));
    write(out / "off" / (name + ".off"), off(mesh));
    write(out / "stl" / (name + "_ascii.stl"), asciiStl(mesh));
    write(out / "stl" / (name + "_binary.stl"), binaryStl(mesh));
  }
  // Volumes in their own formats as written here, and forms the writers never use: Gmsh 2.2,
  // several node blocks, skipped sections, TetGen numbered from 1 with attributes.
  const arap::Mesh bar = arap::makeTetBar(3, 1, 1);
  write(out / "medit" / "bar.mesh", *arap::formatMesh("bar.mesh", bar));
  write(out / "medit" / "tube.mesh", *arap::formatMesh("tube.mesh", meshes.front().second));
  write(out / "medit" / "forms.mesh",
        "# forms\nMeshVersionFormatted 1\nDimension\n2\nVertices 4\n0 0 1\n1 0 1\n1 1 1\n"
        "0 1 1\nEdges 1 1 2 0\nCorners 1 1\nTriangles 2\n1 2 3 0\n1 3 4 0\nEnd\n");
  write(out / "gmsh" / "bar.msh", *arap::formatMesh("bar.msh", bar));
  write(out / "gmsh" / "tube.msh", *arap::formatMesh("tube.msh", meshes.front().second));
  write(out / "gmsh" / "v22.msh",
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 1 \"v\"\n"
        "$EndPhysicalNames\n$Nodes\n5\n10 0 0 0\n7 1 0 0\n30 0 1 0\n4 0 0 1\n5 1 1 1\n"
        "$EndNodes\n$Elements\n3\n1 15 2 0 1 10\n2 4 2 1 1 10 7 30 4\n3 11 0 10 7 30 5 4 4 4 "
        "4 4 4\n$EndElements\n");
  write(out / "gmsh" / "blocks.msh",
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 1\n1 0 0 0 1 1 1 0 0\n"
        "$EndEntities\n$Nodes\n2 4 1 9\n2 1 1 2\n9\n3\n0 0 0 0.5 0.5\n1 0 0 0.5 0.5\n"
        "3 1 0 2\n1\n2\n0 1 0\n0 0 1\n$EndNodes\n$Elements\n2 2 1 2\n1 1 1 1\n1 9 3\n"
        "3 1 4 1\n2 9 3 1 2\n$EndElements\n");
  if (auto files = arap::formatMeshFiles("bar.node", bar))
    write(out / "tetgen" / "bar",
          (*files)[0].contents + std::string(1, '\0') + (*files)[1].contents);
  write(out / "tetgen" / "forms",
        std::string("# points\n5 3 1 1\n1 0 0 0 9 1\n2 1 0 0 9 1\n3 0 1 0 9 0\n4 0 0 1 9 1\n"
                    "5 0 0 -1 9 1\n") +
            '\0' + "2 4 1\n1 1 2 3 4 7\n2 1 3 2 5 7 # second\n");

  // OBJ forms the writer never uses: polygons, negative and forward indices, vt/vn, groups.
  write(out / "obj" / "forms.obj",
        "# forms\no part\ng a\nv 0 0 0\nv 1 0 0 1\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\nvt 0 0\nvt 1 0\n"
        "vn 0 0 1\nf 1/1/1 2/2/1 3//1 4\ns off\nusemtl m\nf -4 -2 -1\nf 1 3 5\nv 2 2 2\n");

  for (const fs::path& folder : {shared / "scenarios", repo / "assets"})
    if (fs::is_directory(folder, ec))
      for (const auto& entry : fs::directory_iterator(folder))
        if (entry.path().extension() == ".json")
          copySmall(entry.path(), out / "scenario" / entry.path().filename());
  arap::Scenario bend = arap::makeBendScenario(meshes.front().second);
  bend.mesh = "tube.obj";
  write(out / "scenario" / "bend.json", arap::toJson(bend));
  bend.energy = arap::EnergyType::SrArap;
  bend.weights = arap::WeightType::Uniform;
  write(out / "scenario" / "sr_arap.json", arap::toJson(bend));

  if (fs::is_directory(repo / "tests/ui/scripts", ec))
    for (const auto& entry : fs::directory_iterator(repo / "tests/ui/scripts"))
      if (entry.path().extension() == ".json")
        copySmall(entry.path(), out / "script" / entry.path().filename());
  write(out / "script" / "events.json",
        R"({"window":[640,480],"events":[{"frame":1,"type":"key","key":"R","action":"press",)"
        R"("mods":["shift"]},{"frame":2,"type":"mouse_move","x":10.5,"y":20},)"
        R"({"frame":3,"type":"mouse_button","button":"left","action":"release"},)"
        R"({"frame":4,"type":"scroll","x":0,"y":-1},{"frame":5,"type":"converge",)"
        R"("iterations":10,"tolerance":1e-4},{"frame":6,"type":"save_mesh","path":"o.obj"},)"
        R"({"frame":7,"type":"quit"}]})");
  std::printf("seeds written to %s\n", out.c_str());
  return 0;
}
