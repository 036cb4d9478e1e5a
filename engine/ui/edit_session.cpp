#include "engine/ui/edit_session.hpp"

#include <cctype>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "arap/generate.hpp"
#include "arap/mesh_io.hpp"
#include "arap/scenario.hpp"
#include "engine/ui/distortion.hpp"

namespace engine::ui {

namespace fs = std::filesystem;

namespace {

/// A failure message for a mesh with nothing to draw, or empty.
std::string emptyMesh(const arap::Mesh& mesh, const std::string& name) {
  if (mesh.faceCount() == 0) return name + ": the mesh has no triangles";
  const arap::Positions& p = mesh.positions;
  const arap::Triangles& t = mesh.triangles;
  for (Eigen::Index f = 0; f < t.rows(); ++f) {
    const Eigen::Vector3d a = p.row(t(f, 0)), b = p.row(t(f, 1)), c = p.row(t(f, 2));
    if ((b - a).cross(c - a).squaredNorm() > 0) return {};
  }
  return name + ": every triangle has zero area (nothing to show or deform)";
}

}  // namespace

arap::Result<Document> readDocument(const fs::path& input, const fs::path& meshRoot) {
  Document doc;
  if (input.empty()) {
    doc.mesh = arap::makeTube();
    doc.meshPath = "tube.obj";
    return doc;
  }
  if (arap::lowerExtension(input) == ".json") {
    auto scenario = arap::loadScenario(input);
    if (!scenario) return scenario.error();
    auto path = arap::resolveMeshPath(*scenario, input, meshRoot);
    if (!path) return path.error();
    auto read = arap::readMesh(*path);
    if (!read) return read.error();
    doc.mesh = std::move(read.value());
    if (auto v = scenario->constraints.validate(doc.mesh.vertexCount()); !v) return v.error();
    doc.energy = scenario->energy;
    doc.weights = scenario->weights;
    doc.srAlpha = scenario->srAlpha;
    doc.constraints = scenario->constraints;
    doc.meshPath = fs::absolute(*path);
    auto dimension = arap::resolveDimension(*scenario, doc.mesh);
    if (!dimension) return arap::makeError(input.string() + ": " + dimension.error().message);
    doc.dimension = *dimension;
  } else {
    auto read = arap::readMesh(input);
    if (!read) return read.error();
    doc.mesh = std::move(read.value());
    doc.meshPath = fs::absolute(input);
    // A bare mesh takes what a scenario saying nothing would: 2 when it is flat.
    doc.dimension = arap::isPlanar(doc.mesh) ? 2 : 3;
  }
  if (auto empty = emptyMesh(doc.mesh, input.string()); !empty.empty())
    return arap::makeError(empty);
  return doc;
}

EditSession::EditSession(StepFactory factory) : factory_(std::move(factory)) {}

EditSession::~EditSession() = default;

void EditSession::close() {
  solver_.reset();
  local_.reset();
  model_.reset();
}

arap::Result<void> EditSession::makeSolver(const std::string& backend) {
  solver_.reset();
  local_.reset();
  auto step = factory_(*model_, backend);
  if (!step) return step.error();
  local_ = std::move(step.value());
  // Behind the renderer: while a drag keeps the solver busy, frames come first.
  arap::SessionOptions options;
  options.background = true;
  solver_ = std::make_unique<SolverDriver>(*model_, *local_, options);
  return {};
}

arap::Result<void> EditSession::open(Document doc, const std::string& backend) {
  solver_.reset();
  local_.reset();
  meshPath_ = doc.meshPath;
  srAlpha_ = doc.srAlpha;
  model_ = std::make_unique<arap::ArapModel>(
      arap::buildModel(std::move(doc.mesh), doc.weights, doc.energy, doc.srAlpha, doc.dimension));
  restEnergy_ = restEdgeEnergy(*model_);
  state_ =
      doc.constraints ? fromConstraints(*doc.constraints, model_->rest.vertexCount()) : EditState{};
  undo_.clear();
  arap::Result<void> made = makeSolver(backend);
  if (!made) {
    if (auto cpu = makeSolver("cpu"); !cpu) return cpu;
  }
  solver_->setConstraints(toConstraints(state_, model_->rest.vertexCount()));
  return made;
}

arap::Result<void> EditSession::configure(arap::EnergyType energy, arap::WeightType weights,
                                          const std::string& backend) {
  if (std::string why = arap::checkModelOptions(model_->rest, energy, model_->dimension);
      !why.empty())
    return arap::makeError(why);
  const arap::Positions pose = solver_->positions();
  solver_.reset();
  local_.reset();
  if (energy != model_->energyType || weights != model_->weightType) {
    arap::Mesh rest = model_->rest;
    model_ = std::make_unique<arap::ArapModel>(
        arap::buildModel(std::move(rest), weights, energy, srAlpha_, model_->dimension));
    restEnergy_ = restEdgeEnergy(*model_);
  }
  arap::Result<void> made = makeSolver(backend);
  if (!made) {
    if (auto cpu = makeSolver("cpu"); !cpu) return cpu;
  }
  solver_->setConstraints(toConstraints(state_, model_->rest.vertexCount()));
  solver_->restorePose(pose);
  return made;
}

void EditSession::stateChanged() {
  solver_->setConstraints(toConstraints(state_, model_->rest.vertexCount()));
}

void EditSession::commit(const std::string& name, const EditState& before,
                         const arap::Positions& poseBefore) {
  undo_.push({name, before, state_, poseBefore, solver_->positions()});
  stateChanged();
}

const EditCommand* EditSession::undo() {
  const EditCommand* c = undo_.undo();
  if (!c) return nullptr;
  state_ = c->before;
  stateChanged();
  solver_->restorePose(c->poseBefore);
  return c;
}

const EditCommand* EditSession::redo() {
  const EditCommand* c = undo_.redo();
  if (!c) return nullptr;
  state_ = c->after;
  stateChanged();
  solver_->restorePose(c->poseAfter);
  return c;
}

void EditSession::resetConstraints() {
  const EditState before = state_;
  state_ = {};
  if (!(state_ == before)) commit("reset constraints", before, solver_->positions());
  solver_->resetPose();
}

arap::Result<void> EditSession::saveMesh(const fs::path& path) const {
  // A volume keeps its tetrahedra: the writer picks the format from the extension.
  return arap::writeMesh(
      path, arap::Mesh{solver_->positions(), model_->rest.triangles, model_->rest.tetrahedra});
}

arap::Result<void> EditSession::saveScenario(const fs::path& path, bool markSaved) {
  arap::Scenario s;
  s.name = path.stem().string();
  s.mesh = meshPath_.string();
  s.energy = model_->energyType;
  s.weights = model_->weightType;
  s.srAlpha = srAlpha_;
  s.constraints = toConstraints(state_, model_->rest.vertexCount());
  // Said only where the file would otherwise be read another way: a flat mesh solved in 3D.
  if (model_->dimension == 2 || arap::isPlanar(model_->rest)) s.dimension = model_->dimension;
  if (meshPath_ == "tube.obj") {
    // The built-in tube has no file: write it beside the scenario so `arap deform` finds it.
    const auto meshFile = path.parent_path() / (s.name + "_mesh.obj");
    if (auto w = arap::writeMesh(meshFile, model_->rest); !w) return w;
    s.mesh = meshFile.filename().string();
  }
  // No "iterations": what the screen shows is the solve run until it stops, which is what
  // `arap deform` does with a scenario that leaves the count to its stopping rule.
  nlohmann::json doc = nlohmann::json::parse(arap::toJson(s));
  doc.erase("iterations");
  auto w = arap::writeFileAtomically(path, doc.dump(1) + "\n");
  if (w && markSaved) undo_.markSaved();
  return w;
}

}  // namespace engine::ui
