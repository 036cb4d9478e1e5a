// trace_timeline TRACE.json OUT.png [--from MS] [--to MS] [--width PX]
// Draws the complete events ("ph": "X") of a Chrome trace-event file as a timeline PNG: one band
// per track (tid) labelled by its thread_name, nested spans stacked, each name in its own colour
// and written inside its bar where it fits, over a time axis in milliseconds. Text uses Dear
// ImGui's built-in bitmap font, rasterised by its font atlas without a window.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <imgui.h>
#include <nlohmann/json.hpp>

#include "engine/render/png.hpp"

namespace {

struct Span {
  std::string name;
  double start = 0, end = 0;  // ms
  int depth = 0;
};

struct Track {
  std::string name;
  std::vector<Span> spans;
  int depths = 1;
};

struct Canvas {
  engine::render::RgbaImage image;
  const ImFont* font = nullptr;
  const unsigned char* atlas = nullptr;
  int atlasWidth = 0, atlasHeight = 0;

  void blend(int x, int y, std::uint32_t rgb, float a) {
    if (x < 0 || y < 0 || x >= int(image.width) || y >= int(image.height)) return;
    std::uint8_t* p = &image.pixels[(std::size_t(y) * image.width + std::size_t(x)) * 4];
    for (int c = 0; c < 3; ++c) {
      const float src = float((rgb >> (16 - 8 * c)) & 0xff);
      p[c] = std::uint8_t(std::lround(src * a + float(p[c]) * (1 - a)));
    }
    p[3] = 255;
  }
  void fill(int x0, int y0, int x1, int y1, std::uint32_t rgb) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) blend(x, y, rgb, 1.0f);
  }
  int textWidth(const std::string& text) const {
    float w = 0;
    for (char c : text) w += font->FindGlyph(ImWchar(c))->AdvanceX;
    return int(std::ceil(w));
  }
  // Text with its top-left corner at (x, y), clipped at x + maxWidth.
  void text(int x, int y, const std::string& s, std::uint32_t rgb, int maxWidth = 1 << 20) {
    float pen = float(x);
    for (char c : s) {
      const ImFontGlyph* g = font->FindGlyph(ImWchar(c));
      const int w = int(g->X1 - g->X0), h = int(g->Y1 - g->Y0);
      const int u = int(std::lround(g->U0 * float(atlasWidth)));
      const int v = int(std::lround(g->V0 * float(atlasHeight)));
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const int px = int(pen + g->X0) + i;
          if (px >= x + maxWidth) continue;
          const float a = float(atlas[std::size_t(v + j) * std::size_t(atlasWidth) + u + i]) / 255;
          if (a > 0) blend(px, y + int(g->Y0) + j, rgb, a);
        }
      pen += g->AdvanceX;
    }
  }
};

// A muted palette; a span's colour follows from its name, so a phase keeps it across frames.
std::uint32_t colourOf(const std::string& name) {
  static constexpr std::uint32_t kPalette[] = {0x8fb8de, 0xf2b880, 0x9bd39b, 0xe89a9a, 0xc3a6e0,
                                               0xd9c27a, 0x86cfc7, 0xe0a6c8, 0xb5c08a, 0xa8b4c8};
  return kPalette[std::hash<std::string>{}(name) % std::size(kPalette)];
}

double niceStep(double range, int ticks) {
  const double raw = range / ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

int usage() {
  std::fprintf(stderr,
               "usage: trace_timeline TRACE.json OUT.png [--from MS] [--to MS] [--width PX]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  double from = -1, to = -1;
  int width = 1200;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--from")
      from = std::atof(argv[i + 1]);
    else if (flag == "--to")
      to = std::atof(argv[i + 1]);
    else if (flag == "--width")
      width = std::clamp(std::atoi(argv[i + 1]), 300, 8000);
    else
      return usage();
  }
  std::ifstream in(argv[1]);
  const nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
  if (doc.is_discarded() || !doc.contains("traceEvents")) {
    std::fprintf(stderr, "error: %s: not a trace-event file\n", argv[1]);
    return 2;
  }

  std::map<int, Track> tracks;  // by tid, which is also their order
  double first = 1e300, last = -1e300;
  for (const auto& e : doc["traceEvents"]) {
    const int tid = e.value("tid", 0);
    const std::string ph = e.value("ph", "");
    if (ph == "M" && e.value("name", "") == "thread_name")
      tracks[tid].name = e["args"].value("name", "");
    if (ph != "X") continue;
    Span s{e.value("name", ""), e.value("ts", 0.0) / 1e3, 0, 0};
    s.end = s.start + e.value("dur", 0.0) / 1e3;
    first = std::min(first, s.start);
    last = std::max(last, s.end);
    tracks[tid].spans.push_back(s);
  }
  if (from < 0) from = first;
  if (to <= from) to = last;
  std::erase_if(tracks, [](const auto& t) { return t.second.spans.empty(); });
  if (tracks.empty() || to <= from) {
    std::fprintf(stderr, "error: %s: no spans in the time range\n", argv[1]);
    return 2;
  }
  // Depths: a span inside another (on the same track) goes one row further down.
  for (auto& [tid, t] : tracks) {
    std::sort(t.spans.begin(), t.spans.end(), [](const Span& a, const Span& b) {
      return a.start != b.start ? a.start < b.start : a.end > b.end;
    });
    std::vector<double> open;
    for (Span& s : t.spans) {
      while (!open.empty() && open.back() <= s.start + 1e-9) open.pop_back();
      s.depth = int(open.size());
      open.push_back(s.end);
      t.depths = std::max(t.depths, s.depth + 1);
    }
  }

  ImGui::CreateContext();
  ImFontAtlas& fonts = *ImGui::GetIO().Fonts;
  const ImFont* font = fonts.AddFontDefault();
  unsigned char* atlas = nullptr;
  int atlasWidth = 0, atlasHeight = 0;
  fonts.GetTexDataAsAlpha8(&atlas, &atlasWidth, &atlasHeight);

  constexpr int kLabel = 130, kAxis = 24, kRow = 16, kGap = 6, kMargin = 8;
  int height = kAxis + kMargin;
  for (const auto& [tid, t] : tracks) height += t.depths * kRow + kGap;
  Canvas c{{std::uint32_t(width), std::uint32_t(height), {}}, font, atlas, atlasWidth, atlasHeight};
  c.image.pixels.assign(std::size_t(width) * std::size_t(height) * 4, 255);
  const double xScale = double(width - kLabel - kMargin) / (to - from);
  const auto xOf = [&](double ms) { return kLabel + int(std::lround((ms - from) * xScale)); };

  // Ticks from the left edge, labelled in milliseconds since it.
  const double step = niceStep(to - from, 10);
  for (int k = 0; from + k * step <= to; ++k) {
    const int x = xOf(from + k * step);
    c.fill(x, kAxis - 4, x + 1, height, 0xe4e4e4);
    char label[32];
    std::snprintf(label, sizeof label, "%g ms", k * step);
    c.text(x + 3, 4, label, 0x555555);
  }
  int y = kAxis;
  for (const auto& [tid, t] : tracks) {
    const int bandHeight = t.depths * kRow + kGap;
    c.fill(0, y, width, y + 1, 0xcccccc);
    c.text(kMargin, y + 3, t.name.empty() ? "track " + std::to_string(tid) : t.name, 0x222222,
           kLabel - kMargin);
    for (const Span& s : t.spans) {
      if (s.end < from || s.start > to) continue;
      const int x0 = std::max(kLabel, xOf(s.start));
      const int x1 = std::max(x0 + 1, std::min(width - kMargin, xOf(s.end)));
      const int top = y + 3 + s.depth * kRow;
      c.fill(x0, top, x1, top + kRow - 2, colourOf(s.name));
      if (c.textWidth(s.name) + 4 <= x1 - x0) c.text(x0 + 2, top, s.name, 0x1a1a1a, x1 - x0 - 2);
    }
    y += bandHeight;
  }
  ImGui::DestroyContext();
  if (auto w = engine::render::writePng(argv[2], c.image); !w) {
    std::fprintf(stderr, "error: %s\n", w.error().message.c_str());
    return 2;
  }
  return 0;
}
