#include "deform_report.hpp"

#include <nlohmann/json.hpp>

#include "deform_job.hpp"

namespace app {

DeformReport reportOf(const DeformResult& r) {
  DeformReport report;
  report.scenario = r.scenario.name;
  report.mesh = r.meshPath.string();
  report.vertices = r.model->rest.vertexCount();
  report.faces = r.model->rest.faceCount();
  report.freeVertices = r.freeVertices;
  report.energyType = r.model->energyType;
  report.weightType = r.model->weightType;
  report.backend = r.backend;
  report.fallback = r.fallback;
  report.polish = r.polish;
  report.solver = r.solver;
  report.factorizeMs = r.factorizeMs;
  report.ordering = r.ordering;
  report.acceleration = r.acceleration;
  report.accelWindow = r.accelWindow;
  report.tolerance = r.tolerance;
  report.converged = r.converged;
  report.iterations = r.iterations;
  report.multires = r.multires;
  report.multiresReason = r.multiresReason;
  report.energy = r.energy;
  return report;
}

std::string reportJson(const DeformReport& r) {
  nlohmann::json doc = {{"scenario", r.scenario},
                        {"mesh", r.mesh},
                        {"vertices", r.vertices},
                        {"faces", r.faces},
                        {"free_vertices", r.freeVertices},
                        {"energy_type", std::string(arap::toString(r.energyType))},
                        {"weights", std::string(arap::toString(r.weightType))},
                        {"backend", r.backend},
                        {"backend_fallback", r.fallback},
                        {"backend_polish", r.polish},
                        {"solver", r.solver},
                        {"factorize_ms", r.factorizeMs},
                        {"ordering", r.ordering},
                        {"accel", std::string(arap::toString(r.acceleration))},
                        {"accel_window", r.accelWindow},
                        {"tolerance", r.tolerance},
                        {"converged", r.converged},
                        {"iterations", nlohmann::json::array()},
                        {"energy", r.energy}};
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& l : r.multires)
    levels.push_back({{"level", l.level},
                      {"vertices", l.vertices},
                      {"weights", l.weights},
                      {"iterations", l.iterations},
                      {"ms", l.ms},
                      {"setup_ms", l.setupMs},
                      {"converged", l.converged}});
  doc["multires"] = {
      {"used", !r.multires.empty()}, {"reason", r.multiresReason}, {"levels", std::move(levels)}};
  for (const auto& it : r.iterations)
    doc["iterations"].push_back({{"energy", it.energy},
                                 {"ms", it.ms},
                                 {"local_ms", it.localMs},
                                 {"global_ms", it.globalMs},
                                 {"accel_ms", it.accelMs},
                                 {"accelerated", it.accelerated},
                                 {"uphill", it.uphill},
                                 {"residual", it.residual}});
  return doc.dump(2) + "\n";
}

}  // namespace app
