#include "omnitune/ident/plot.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

namespace omnitune::ident {

namespace {

namespace fs = std::filesystem;

struct Rgb {
  int r, g, b;
};
constexpr Rgb kPalette[] = {{0, 0, 0},     {213, 46, 42},  {31, 100, 200}, {40, 150, 60},
                            {240, 140, 20}, {130, 60, 170}, {150, 150, 150}};
constexpr int kColors = static_cast<int>(sizeof(kPalette) / sizeof(kPalette[0]));

std::string Device(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".png") return "pngcairo";
  if (ext == ".svg") return "svgcairo";
  throw std::invalid_argument(path + ": unknown plot format '" + ext + "', expected .png or .svg");
}

void CheckTarget(const std::string& path, const PlotFileOptions& o) {
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) {
    throw std::invalid_argument(path + ": cannot write the plot, folder '" + dir.string() + "' does not exist");
  }
  if (o.width < 100 || o.width > 10000 || o.height < 100 || o.height > 10000) {
    throw std::invalid_argument(path + ": plot size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                                ", expected 100 .. 10000 pixels each way");
  }
}

// One PLplot stream for one file, ended (and the file closed) on destruction.
class Stream {
 public:
  Stream(const std::string& path, int width, int height, int columns, int rows) {
    plgstrm(&previous_);
    plmkstrm(&stream_);
    plsstrm(stream_);
    const std::string device = Device(path);
    plsdev(device.c_str());
    plsfnam(path.c_str());
    const std::string geometry = std::to_string(width) + "x" + std::to_string(height);
    plsetopt("geometry", geometry.c_str());
    for (int i = 0; i < kColors; ++i) plscol0(i + 1, kPalette[i].r, kPalette[i].g, kPalette[i].b);
    plscolbg(255, 255, 255);
    plssub(columns, rows);
    plinit();
    // Colour 0 is the background; map our palette to 1..kColors.
    plscol0(0, 255, 255, 255);
    for (int i = 0; i < kColors; ++i) plscol0(i + 1, kPalette[i].r, kPalette[i].g, kPalette[i].b);
  }
  ~Stream() {
    plend1();
    plsstrm(previous_);
  }
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;

 private:
  PLINT stream_ = 0;
  PLINT previous_ = 0;
};

PLINT ColorIndex(int color) { return static_cast<PLINT>(((color % kColors) + kColors) % kColors + 1); }

void Draw(const Plot& plot, double char_scale) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : plot.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  if (!(x1 >= x0)) x0 = 0.0, x1 = 1.0, y0 = 0.0, y1 = 1.0;
  if (x1 == x0) x0 -= 0.5, x1 += 0.5;
  if (y1 == y0) y0 -= 0.5, y1 += 0.5;
  const double my = 0.05 * (y1 - y0);
  pladv(0);
  plschr(0.0, char_scale);
  plvsta();
  plwind(x0, x1, y0 - my, y1 + my);
  plcol0(ColorIndex(0));
  plwidth(1.0);
  plbox("bcnstg", 0.0, 0, "bcnstgv", 0.0, 0);
  pllab(plot.x_label.c_str(), plot.y_label.c_str(), plot.title.c_str());

  std::vector<PLINT> opts, colors, line_styles, symbol_colors, symbol_numbers;
  std::vector<PLFLT> line_widths, symbol_scales;
  std::vector<const char*> texts, symbols;
  for (const auto& s : plot.series) {
    std::vector<PLFLT> xs, ys;
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xs.push_back(s.x[i]);
      ys.push_back(s.y[i]);
    }
    plcol0(ColorIndex(s.color));
    if (!xs.empty()) {
      if (s.style == PlotStyle::kLine) {
        plwidth(2.0);
        plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
        plwidth(1.0);
      } else {
        plssym(0.0, 0.6);
        plstring(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), "#(210)");
      }
    }
    if (s.label.empty()) continue;
    opts.push_back(s.style == PlotStyle::kLine ? PL_LEGEND_LINE : PL_LEGEND_SYMBOL);
    colors.push_back(ColorIndex(s.color));
    line_styles.push_back(1);
    line_widths.push_back(2.0);
    symbol_colors.push_back(ColorIndex(s.color));
    symbol_scales.push_back(0.8);
    symbol_numbers.push_back(3);
    texts.push_back(s.label.c_str());
    symbols.push_back("#(210)");
  }
  if (!texts.empty()) {
    PLFLT w = 0.0, h = 0.0;
    const auto nl = static_cast<PLINT>(texts.size());
    std::vector<PLINT> text_colors(texts.size(), ColorIndex(0));
    plcol0(ColorIndex(0));
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, PL_POSITION_RIGHT | PL_POSITION_BOTTOM |
                                                                       PL_POSITION_INSIDE,
             0.02, 0.02, 0.08, 0, ColorIndex(0), 1, 0, 0, nl, opts.data(), 0.8, 0.8, 1.8, 0.0,
             text_colors.data(), texts.data(), nullptr, nullptr, nullptr, nullptr, colors.data(),
             line_styles.data(), line_widths.data(), symbol_colors.data(), symbol_scales.data(),
             symbol_numbers.data(), symbols.data());
  }
}

}  // namespace

void WritePlot(const std::string& path, const Plot& plot, const PlotFileOptions& options) {
  Device(path);
  CheckTarget(path, options);
  Stream stream(path, options.width, options.height, 1, 1);
  Draw(plot, 1.0);
}

void WritePlotGrid(const std::string& path, const std::vector<Plot>& plots, int columns,
                   const PlotFileOptions& options) {
  Device(path);
  CheckTarget(path, options);
  if (columns < 1) throw std::invalid_argument(path + ": plot grid with " + std::to_string(columns) + " columns, expected >= 1");
  const int n = std::max<int>(1, static_cast<int>(plots.size()));
  const int cols = std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  Stream stream(path, options.width, options.height, cols, rows);
  for (const auto& p : plots) Draw(p, cols > 4 ? 0.6 : 0.8);
}

}  // namespace omnitune::ident
