#include "engine/ui/profile.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "arap/mesh_io.hpp"

namespace engine::ui {

std::size_t residentBytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long long size = 0, resident = 0;
  const int read = std::fscanf(f, "%llu %llu", &size, &resident);
  std::fclose(f);
  const long page = ::sysconf(_SC_PAGESIZE);
  return read == 2 && page > 0 ? std::size_t(resident) * std::size_t(page) : 0;
}

Distribution distributionOf(std::vector<double> values) {
  Distribution d;
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  const auto rank = [&](double q) {
    const auto i = static_cast<std::size_t>(std::ceil(q * double(values.size())));
    return values[std::clamp<std::size_t>(i, 1, values.size()) - 1];
  };
  d.median = rank(0.5);
  d.p90 = rank(0.9);
  d.p99 = rank(0.99);
  d.max = values.back();
  d.mean = std::accumulate(values.begin(), values.end(), 0.0) / double(values.size());
  return d;
}

namespace {

nlohmann::json toJson(const Distribution& d) {
  return {{"median", d.median}, {"p90", d.p90}, {"p99", d.p99}, {"max", d.max}, {"mean", d.mean}};
}

template <class F>
Distribution over(const std::vector<FrameSample>& frames, F field) {
  std::vector<double> v;
  v.reserve(frames.size());
  for (const auto& f : frames) v.push_back(field(f));
  return distributionOf(std::move(v));
}

}  // namespace

std::string Profile::toJson() const {
  using nlohmann::json;
  // The first frames include pipeline warm-up; the summary leaves out the first two.
  const std::vector<FrameSample> steady(frames.size() > 4 ? frames.begin() + 2 : frames.begin(),
                                        frames.end());
  const Distribution wall = over(steady, [](const FrameSample& f) { return f.wallMs; });
  json summary = {
      {"frames", steady.size()},
      {"wall_ms", engine::ui::toJson(wall)},
      {"fps_median", wall.median > 0 ? 1000.0 / wall.median : 0.0},
      {"local_ms", engine::ui::toJson(over(steady, [](const auto& f) { return f.localMs; }))},
      {"solve_ms", engine::ui::toJson(over(steady, [](const auto& f) { return f.solveMs; }))},
      {"upload_ms", engine::ui::toJson(over(steady, [](const auto& f) { return f.uploadMs; }))},
      {"overlay_vertices",
       engine::ui::toJson(over(steady, [](const auto& f) { return double(f.overlayVertices); }))},
      {"gpu_ms",
       {{"normals", engine::ui::toJson(over(steady, [](const auto& f) { return f.normalsMs; }))},
        {"scene", engine::ui::toJson(over(steady, [](const auto& f) { return f.sceneMs; }))},
        {"ssao", engine::ui::toJson(over(steady, [](const auto& f) { return f.ssaoMs; }))},
        {"blur", engine::ui::toJson(over(steady, [](const auto& f) { return f.blurMs; }))},
        {"composite",
         engine::ui::toJson(over(steady, [](const auto& f) { return f.compositeMs; }))}}}};
  if (!frames.empty()) {
    double peak = 0;
    for (const auto& f : frames) peak = std::max(peak, f.rssMiB);
    summary["rss_mib"] = {
        {"first", frames.front().rssMiB}, {"last", frames.back().rssMiB}, {"max", peak}};
  }
  json list = json::array();
  for (const auto& f : frames)
    list.push_back({{"frame", f.frame},
                    {"wall_ms", f.wallMs},
                    {"local_ms", f.localMs},
                    {"solve_ms", f.solveMs},
                    {"upload_ms", f.uploadMs},
                    {"iterations", f.iterations},
                    {"energy", f.energy},
                    {"rss_mib", f.rssMiB},
                    {"overlay_vertices", f.overlayVertices},
                    {"gpu_ms",
                     {{"normals", f.normalsMs},
                      {"scene", f.sceneMs},
                      {"ssao", f.ssaoMs},
                      {"blur", f.blurMs},
                      {"composite", f.compositeMs}}}});
  json doc = {{"mesh", mesh},
              {"backend", backend},
              {"device", device},
              {"window", {width, height}},
              {"iterations_per_frame", iterationsPerFrame},
              {"summary", summary},
              {"frames", list}};
  return doc.dump(1) + "\n";
}

arap::Result<void> Profile::write(const std::filesystem::path& path) const {
  return arap::writeFileAtomically(path, toJson());
}

}  // namespace engine::ui
