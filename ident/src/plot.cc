#include "omnitune/ident/plot.h"

#include <fcntl.h>
#include <plplot.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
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

// Whether the plot file is whole: cairo does not report a failed write (a full disk leaves an empty
// or cut PNG behind an exit 0), so the file is read back: a PNG ends with its IEND chunk, an SVG
// with its closing tag.
bool Complete(const fs::path& file, const std::string& device) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 16) return false;
  const std::streamoff tail = std::min<std::streamoff>(size, 64);
  std::string end(static_cast<std::size_t>(tail), '\0');
  in.seekg(size - tail);
  in.read(end.data(), tail);
  if (!in) return false;
  if (device == "pngcairo") {
    static const unsigned char kIend[] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
    return std::memcmp(end.data() + end.size() - sizeof kIend, kIend, sizeof kIend) == 0;
  }
  return end.find("</svg>") != std::string::npos;
}

// Draws into a temporary file beside `path` (same extension, so the same device), checks it is
// whole, and renames it into place: a plot is written completely or not at all.
template <typename DrawFn>
void WritePlotFile(const std::string& path, DrawFn draw) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::random_device rd;
  const fs::path tmp = dir / (".tmp" + std::to_string(rd()) + "-" + target.stem().string().substr(0, 64) +
                              target.extension().string());
  const std::string device = Device(path);
  // Created here first: PLplot ends the process (exit 1) when it cannot open its output file.
  {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int error = errno;
      throw std::invalid_argument(path + ": cannot write the plot (" + std::strerror(error) + ")");
    }
    ::close(fd);
  }
  try {
    draw(tmp.string());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  if (!Complete(tmp, device)) {
    fs::remove(tmp, ec);
    throw std::invalid_argument(path + ": write failed: the plot file came out incomplete (a full disk or a "
                                "file system that refuses the write); nothing was replaced");
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::invalid_argument(path + ": cannot write the plot (" + ec.message() + ")");
  }
}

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
  y0 -= my;
  y1 += my;
  if (std::isfinite(plot.x_min)) x0 = plot.x_min;
  if (std::isfinite(plot.x_max)) x1 = plot.x_max;
  if (std::isfinite(plot.y_min)) y0 = plot.y_min;
  if (std::isfinite(plot.y_max)) y1 = plot.y_max;
  if (!(x1 > x0)) x1 = x0 + 1.0;
  if (!(y1 > y0)) y1 = y0 + 1.0;

  const bool legend = std::any_of(plot.series.begin(), plot.series.end(), [](const auto& s) { return !s.label.empty(); });
  std::size_t longest = legend ? plot.legend_chars : 0;
  for (const auto& s : plot.series) longest = std::max(longest, s.label.size());
  pladv(0);
  plschr(0.0, char_scale);
  PLFLT def_ht = 0.0, ht = 0.0;
  plgchr(&def_ht, &ht);
  PLFLT sx0 = 0.0, sx1 = 0.0, sy0 = 0.0, sy1 = 0.0;
  plgspa(&sx0, &sx1, &sy0, &sy1);
  const double page_w = std::max(1.0, sx1 - sx0), page_h = std::max(1.0, sy1 - sy0);
  // Margins in character heights, so that labels fit whatever the size of the (sub)page.
  const double left = std::min(0.35, 7.5 * ht / page_w);
  const double bottom = std::min(0.35, 5.0 * ht / page_h);
  const double top = 1.0 - std::min(0.35, (plot.subtitle.empty() ? 3.2 : 4.8) * ht / page_h);
  // The legend gets a column of its own on the right of the box, sized to its longest entry.
  // Its width (measured on pngcairo output): about 0.8 ht per character of text, 6 ht of
  // symbol, offsets and box, and the sample line, 8 % of the box's width.
  const double legend_text = (0.8 * static_cast<double>(longest) + 6.0) * ht / page_w;
  const double right = legend ? std::max(0.45, (0.98 - legend_text + 0.08 * left) / 1.08)
                              : 1.0 - std::min(0.2, 2.5 * ht / page_w);
  double vl = left, vr = right;  // the box's horizontal extent in the subpage
  if (plot.legend_only) {
    plvpor(0.05, 0.95, 0.05, 0.75);
    plwind(0.0, 1.0, 0.0, 1.0);
  } else if (plot.equal_aspect) {
    // The largest box of the data's aspect inside [left, right] x [bottom, top], centred.
    const double aspect = (y1 - y0) / (x1 - x0);
    const double avail_w = (right - left) * page_w, avail_h = (top - bottom) * page_h;
    const double w = std::min(avail_w, avail_h / aspect), h = w * aspect;
    vl = left + 0.5 * (avail_w - w) / page_w;
    vr = vl + w / page_w;
    const double vb = bottom + 0.5 * (avail_h - h) / page_h;
    plvpor(vl, vr, vb, vb + h / page_h);
  } else {
    plvpor(left, right, bottom, top);
  }
  if (!plot.legend_only) {
    plwind(x0, x1, y0, y1);
    plsxax(6, 0);  // plain numbers, no "(x10^n)" label in the corner
    plsyax(6, 0);
    plcol0(ColorIndex(6));
    plwidth(0.5);
    plbox("g", 0.0, 0, "g", 0.0, 0);
    plcol0(ColorIndex(0));
    plwidth(1.0);
    plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
    pllab(plot.x_label.c_str(), plot.y_label.c_str(), "");
  }
  // Titles shrink until they fit the (sub)page (a sans-serif character is about 0.7 of its
  // height wide); they are centred on the box and legend together.
  {
    const double box_mm = 0.96 * page_w;
    const double need_mm = 0.7 * ht * 1.1 * static_cast<double>(plot.title.size());
    const double scale = need_mm > box_mm && need_mm > 0.0 ? box_mm / need_mm : 1.0;
    // The subpage's middle in the viewport's fraction: the viewport spans [left, right] of it.
    const double centre = plot.legend_only ? 0.5 : (0.5 - vl) / (vr - vl);
    plschr(0.0, char_scale * 1.1 * scale);
    const double title_line = plot.subtitle.empty() ? 1.0 : 2.4;
    plmtex("t", title_line / scale, centre, 0.5, plot.title.c_str());
    if (!plot.subtitle.empty()) {
      const double need_sub = 0.7 * ht * 0.9 * static_cast<double>(plot.subtitle.size());
      const double sub_scale = need_sub > box_mm && need_sub > 0.0 ? box_mm / need_sub : 1.0;
      plschr(0.0, char_scale * 0.9 * sub_scale);
      plmtex("t", 0.8 / sub_scale, centre, 0.5, plot.subtitle.c_str());
    }
    plschr(0.0, char_scale);
  }

  std::vector<PLINT> opts, colors, line_styles, symbol_colors, symbol_numbers;
  std::vector<PLFLT> line_widths, symbol_scales;
  std::vector<const char*> texts, symbols;
  static const char* const kDot = "#[0x25cf]";  // BLACK CIRCLE
  for (const auto& s : plot.series) {
    std::vector<PLFLT> xs, ys;
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xs.push_back(s.x[i]);
      ys.push_back(s.y[i]);
    }
    plcol0(ColorIndex(s.color));
    if (!xs.empty() && !plot.legend_only) {
      if (s.style == PlotStyle::kLine) {
        plwidth(2.0 * s.width);
        pllsty(s.dashed ? 2 : 1);
        plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
        pllsty(1);
        plwidth(1.0);
      } else {
        plschr(0.0, char_scale * 0.45 * s.width);
        plstring(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), kDot);
        plschr(0.0, char_scale);
      }
    }
    if (s.label.empty()) continue;
    opts.push_back(s.style == PlotStyle::kLine ? PL_LEGEND_LINE : PL_LEGEND_SYMBOL);
    colors.push_back(ColorIndex(s.color));
    line_styles.push_back(s.dashed ? 2 : 1);
    line_widths.push_back(2.0 * s.width);
    symbol_colors.push_back(ColorIndex(s.color));
    symbol_scales.push_back(0.6 * s.width);
    symbol_numbers.push_back(1);
    texts.push_back(s.label.c_str());
    symbols.push_back(kDot);
  }
  if (!texts.empty()) {
    PLFLT w = 0.0, h = 0.0;
    const auto nl = static_cast<PLINT>(texts.size());
    std::vector<PLINT> text_colors(texts.size(), ColorIndex(0));
    plcol0(ColorIndex(0));
    const PLINT position = plot.legend_only ? PL_POSITION_TOP | PL_POSITION_INSIDE
                                            : PL_POSITION_RIGHT | PL_POSITION_OUTSIDE;
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, 0.02, plot.legend_only ? 0.2 : 0.0, 0.06, 0, ColorIndex(0), 1, 0, 0, nl, opts.data(), 0.8, 0.8, 1.6, 0.0,
             text_colors.data(), texts.data(), nullptr, nullptr, nullptr, nullptr, colors.data(),
             line_styles.data(), line_widths.data(), symbol_colors.data(), symbol_scales.data(),
             symbol_numbers.data(), symbols.data());
  }
}

}  // namespace

}  // namespace omnitune::ident

// The module's entry points (libomnitune_plot.so, reached through WritePlot and WritePlotGrid in
// plot_module.cc); they throw std::invalid_argument for a bad target, as documented in plot.h.
extern "C" __attribute__((visibility("default"))) void omnitune_write_plot(
    const std::string* path, const omnitune::ident::Plot* plot, const omnitune::ident::PlotFileOptions* options) {
  using namespace omnitune::ident;
  Device(*path);
  CheckTarget(*path, *options);
  WritePlotFile(*path, [&](const std::string& file) {
    Stream stream(file, options->width, options->height, 1, 1);
    Draw(*plot, 1.0);
  });
}

extern "C" __attribute__((visibility("default"))) void omnitune_write_plot_grid(
    const std::string* path, const std::vector<omnitune::ident::Plot>* plots, int columns,
    const omnitune::ident::PlotFileOptions* options) {
  using namespace omnitune::ident;
  Device(*path);
  CheckTarget(*path, *options);
  if (columns < 1) throw std::invalid_argument(*path + ": plot grid with " + std::to_string(columns) + " columns, expected >= 1");
  const int n = std::max<int>(1, static_cast<int>(plots->size()));
  const int cols = std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  WritePlotFile(*path, [&](const std::string& file) {
    Stream stream(file, options->width, options->height, cols, rows);
    for (const auto& p : *plots) Draw(p, cols > 4 ? 0.6 : 0.8);
  });
}
