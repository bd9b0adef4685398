#include "report.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "report_charts_js.h"  // kReportChartsJs: workflow/src/report_charts.js, embedded at build time

namespace omnitune::workflow {

namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Inline Markdown the report uses: `code` spans only.
std::string InlineHtml(const std::string& s) {
  std::string out;
  bool code = false;
  for (char c : s) {
    if (c == '`') {
      out += code ? "</code>" : "<code>";
      code = !code;
    } else {
      out += Escape(std::string(1, c));
    }
  }
  if (code) out += "</code>";
  return out;
}

std::string Base64(const std::string& bytes) {
  static const char* const kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto a = static_cast<unsigned char>(bytes[i]), b = static_cast<unsigned char>(bytes[i + 1]),
               c = static_cast<unsigned char>(bytes[i + 2]);
    out += kTable[a >> 2];
    out += kTable[((a & 3) << 4) | (b >> 4)];
    out += kTable[((b & 15) << 2) | (c >> 6)];
    out += kTable[c & 63];
  }
  if (i + 1 == bytes.size()) {
    const auto a = static_cast<unsigned char>(bytes[i]);
    out += kTable[a >> 2];
    out += kTable[(a & 3) << 4];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const auto a = static_cast<unsigned char>(bytes[i]), b = static_cast<unsigned char>(bytes[i + 1]);
    out += kTable[a >> 2];
    out += kTable[((a & 3) << 4) | (b >> 4)];
    out += kTable[(b & 15) << 2];
    out += '=';
  }
  return out;
}

// The alt text of a figure: its caption up to the first ':' (at most 80 characters).
std::string ShortLabel(const std::string& caption) {
  std::string s = caption.substr(0, caption.find(':'));
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  std::string out;
  for (char c : s) out += (c == '[' || c == ']') ? '(' : c;
  return out;
}

// A cell that reads as a number (with a sign, a percent or an exponent): right-aligned in HTML.
bool Numeric(const std::string& s) {
  bool digit = false;
  for (char c : s) {
    if (c >= '0' && c <= '9') {
      digit = true;
    } else if (std::string_view("+-.eE %").find(c) == std::string_view::npos) {
      return false;
    }
  }
  return digit;
}

std::string Cell(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

// A value for the page: five significant digits (what a reader can see), null when not finite.
nlohmann::json ChartNumber(double v) {
  if (!std::isfinite(v)) return nullptr;
  return std::stod(fmt::format("{:.5g}", v));
}

nlohmann::json ChartLimit(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The panels as the chart script reads them; long series thinned to at most `points` samples
// (every k-th, the last one kept).
std::vector<std::string> PanelsJson(const std::vector<ident::Plot>& panels, std::size_t points) {
  std::vector<std::string> out;
  for (const ident::Plot& p : panels) {
    if (p.legend_only) continue;
    nlohmann::json series = nlohmann::json::array();
    for (const ident::PlotSeries& s : p.series) {
      const std::size_t n = std::min(s.x.size(), s.y.size());
      const std::size_t stride = n > points ? (n + points - 1) / points : 1;
      nlohmann::json x = nlohmann::json::array(), y = nlohmann::json::array();
      for (std::size_t k = 0; k < n; k += stride) {
        x.push_back(ChartNumber(s.x[k]));
        y.push_back(ChartNumber(s.y[k]));
      }
      if (n > 0 && (n - 1) % stride != 0) {
        x.push_back(ChartNumber(s.x[n - 1]));
        y.push_back(ChartNumber(s.y[n - 1]));
      }
      series.push_back({{"x", x},
                        {"y", y},
                        {"label", s.label},
                        {"style", s.style == ident::PlotStyle::kMarkers ? "markers" : "line"},
                        {"color", s.color},
                        {"width", s.width},
                        {"dashed", s.dashed}});
    }
    const nlohmann::json plot = {{"title", p.title},
                   {"subtitle", p.subtitle},
                   {"x_label", p.x_label},
                   {"y_label", p.y_label},
                   {"x_min", ChartLimit(p.x_min)},
                   {"x_max", ChartLimit(p.x_max)},
                   {"y_min", ChartLimit(p.y_min)},
                   {"y_max", ChartLimit(p.y_max)},
                   {"equal_aspect", p.equal_aspect},
                   {"series", series}};
    out.push_back(plot.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  return out;
}

}  // namespace

void ReportDocument::Heading(int level, const std::string& text) {
  blocks_.push_back({Block::Kind::kHeading, level, text, "", {}, {}, {}});
}
void ReportDocument::Paragraph(const std::string& text) { blocks_.push_back({Block::Kind::kParagraph, 0, text, "", {}, {}, {}}); }
void ReportDocument::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  blocks_.push_back({Block::Kind::kTable, 0, "", "", {}, header, rows});
}
void ReportDocument::Code(const std::string& language, const std::string& text) {
  blocks_.push_back({Block::Kind::kCode, 0, text, language, {}, {}, {}});
}
void ReportDocument::Figure(const std::string& file, const std::string& caption, const std::vector<ident::Plot>& panels) {
  blocks_.push_back({Block::Kind::kFigure, 0, file, caption, PanelsJson(panels, kChartPoints), {}, {}});
}

std::size_t ReportDocument::Charts() const {
  std::size_t n = 0;
  for (const auto& b : blocks_) n += b.panels.size();
  return n;
}

std::vector<std::string> ReportDocument::Figures() const {
  std::vector<std::string> out;
  for (const auto& b : blocks_) {
    if (b.kind == Block::Kind::kFigure) out.push_back(b.text);
  }
  return out;
}

std::string ReportDocument::Markdown() const {
  std::ostringstream md;
  for (const auto& b : blocks_) {
    switch (b.kind) {
      case Block::Kind::kHeading: md << std::string(static_cast<std::size_t>(b.level), '#') << ' ' << b.text << "\n\n"; break;
      case Block::Kind::kParagraph: md << b.text << "\n\n"; break;
      case Block::Kind::kCode: md << "```" << b.extra << "\n" << b.text << (b.text.empty() || b.text.back() != '\n' ? "\n" : "") << "```\n\n"; break;
      case Block::Kind::kTable: {
        md << '|';
        for (const auto& h : b.header) md << ' ' << Cell(h) << " |";
        md << "\n|";
        for (std::size_t i = 0; i < b.header.size(); ++i) md << "---|";
        md << '\n';
        for (const auto& r : b.rows) {
          md << '|';
          for (const auto& c : r) md << ' ' << Cell(c) << " |";
          md << '\n';
        }
        md << '\n';
        break;
      }
      case Block::Kind::kFigure: md << "![" << ShortLabel(b.extra) << "](" << b.text << ")\n\n*" << b.extra << "*\n\n"; break;
    }
  }
  return md.str();
}

std::string ReportDocument::Html(const std::string& folder) const {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>omnitune pipeline report</title>\n"
       "<style>\nbody{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}\n"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}"
       "th{background:#eee}td.n{text-align:right}\n"
       "figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-style:italic;"
       "color:#444;margin-top:.3em}\npre{background:#f6f6f6;padding:.6em;overflow-x:auto}\n"
       ".charts{display:grid;grid-template-columns:repeat(auto-fill,minmax(340px,1fr));gap:8px}"
       ".chart{position:relative;border:1px solid #ddd;padding:2px}.chart-svg{display:block;cursor:crosshair;"
       "user-select:none}.chart-tip{position:absolute;display:none;background:#fffbe6;border:1px solid #999;"
       "padding:2px 5px;font-size:12px;pointer-events:none;white-space:nowrap}.chart-legend{font-size:12px;"
       "padding:2px 4px}.chart-key{margin-right:12px;cursor:pointer}.chart-key i{display:inline-block;width:12px;"
       "height:3px;margin-right:4px;vertical-align:middle}.hint{color:#777;font-size:90%}"
       "details summary{cursor:pointer;color:#555;font-size:90%}\n</style>\n</head>\n"
       "<body data-figures-loaded=\"pending\">\n";
  for (const auto& b : blocks_) {
    switch (b.kind) {
      case Block::Kind::kHeading: h << "<h" << b.level << '>' << InlineHtml(b.text) << "</h" << b.level << ">\n"; break;
      case Block::Kind::kParagraph: h << "<p>" << InlineHtml(b.text) << "</p>\n"; break;
      case Block::Kind::kCode: h << "<pre><code>" << Escape(b.text) << "</code></pre>\n"; break;
      case Block::Kind::kTable: {
        h << "<table>\n<tr>";
        for (const auto& c : b.header) h << "<th>" << InlineHtml(c) << "</th>";
        h << "</tr>\n";
        for (const auto& r : b.rows) {
          h << "<tr>";
          for (const auto& c : r) h << (Numeric(c) ? "<td class=\"n\">" : "<td>") << InlineHtml(c) << "</td>";
          h << "</tr>\n";
        }
        h << "</table>\n";
        break;
      }
      case Block::Kind::kFigure: {
        const std::filesystem::path p = std::filesystem::path(folder) / b.text;
        std::ifstream in(p, std::ios::binary);
        if (!in) throw std::runtime_error("report: cannot read the figure " + p.string());
        std::ostringstream bytes;
        bytes << in.rdbuf();
        const std::string img = "<img src=\"data:image/png;base64," + Base64(bytes.str()) + "\" alt=\"" +
                                Escape(ShortLabel(b.extra)) + "\" data-file=\"" + Escape(b.text) + "\">";
        if (b.panels.empty()) {
          h << "<figure>" << img << "<figcaption>" << InlineHtml(b.extra) << "</figcaption></figure>\n";
          break;
        }
        // The panels as charts: one div per panel, its plot as an attribute.
        h << "<figure class=\"interactive\"><div class=\"charts\">";
        for (const std::string& panel : b.panels) {
          h << "<div class=\"chart\" data-height=\"" << (b.panels.size() > 4 ? 240 : 320) << "\" data-plot=\""
            << Escape(panel) << "\"></div>";
        }
        h << "</div><figcaption>" << InlineHtml(b.extra)
          << " <span class=\"hint\">(drag to zoom, double-click to return, hover for values, click a legend "
             "entry to hide it)</span></figcaption><details><summary>the same figure as an image (PNG, "
          << Escape(b.text) << ")</summary>" << img << "</details></figure>\n";
        break;
      }
    }
  }
  // Marks the page once every figure has decoded: a headless browser reads the attribute back.
  h << "<script>\nwindow.addEventListener('load',function(){var imgs=Array.prototype.slice.call(document.images);\n"
       "var bad=imgs.filter(function(i){return !(i.complete&&i.naturalWidth>0);}).length;\n"
       "document.body.setAttribute('data-figures-count',String(imgs.length));\n"
       "document.body.setAttribute('data-figures-loaded',bad===0?'all':'missing '+bad);});\n</script>\n";
  if (Charts() > 0) h << "<script>\n" << kReportChartsJs << "</script>\n";
  h << "</body>\n</html>\n";
  return h.str();
}

}  // namespace omnitune::workflow
