#pragma once
// The pipeline's report as a small document (headings, paragraphs, tables, code, figures),
// rendered twice with the same content: report.md with the PNG figures beside it, and a single
// self-contained report.html whose figures are embedded as data URIs (for mailing around).
// Figures given with their panels (the data they were drawn from) are interactive charts in
// report.html (zoom, hover, series on and off; report_charts.js, embedded at build time), with
// the PNG kept under them.

#include <string>
#include <vector>

#include "omnitune/ident/plot.h"

namespace omnitune::workflow {

class ReportDocument {
 public:
  void Heading(int level, const std::string& text);
  void Paragraph(const std::string& text);
  /// Columns carry their unit in the header text, e.g. "e_d,max [m]".
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  void Code(const std::string& language, const std::string& text);
  /// `file` relative to the report's folder (a PNG written there); `panels`, when given, are
  /// drawn as interactive charts in report.html (series of more than kChartPoints points are
  /// thinned to that many for the page).
  void Figure(const std::string& file, const std::string& caption, const std::vector<ident::Plot>& panels = {});
  static constexpr std::size_t kChartPoints = 1500;

  /// The Markdown text; figures as ![caption](file) followed by the caption in italics.
  [[nodiscard]] std::string Markdown() const;
  /// The HTML page; figures read from `folder` / file and embedded as base64 data URIs. A
  /// script sets data-figures-loaded on <body> to "all" at the load event when every image has a
  /// natural width (or to "missing N" when N did not), and data-figures-count to the number of
  /// images; the chart script sets data-charts-count and data-charts-rendered ("all", or
  /// "failed N"), and with the page's #selftest fragment hovers and zooms the first chart and
  /// says how that went in data-selftest; a headless browser test reads them back. Throws
  /// std::runtime_error when a figure cannot be read.
  [[nodiscard]] std::string Html(const std::string& folder) const;
  /// The figure files, in order.
  [[nodiscard]] std::vector<std::string> Figures() const;
  /// The interactive charts report.html holds (the panels of every figure given with them).
  [[nodiscard]] std::size_t Charts() const;

 private:
  struct Block {
    enum class Kind { kHeading, kParagraph, kTable, kCode, kFigure } kind;
    int level = 0;
    std::string text, extra;  // heading/paragraph/code text (extra: code language); figure file and caption
    std::vector<std::string> panels;  // a figure's panels, one JSON plot each (none: a plain image)
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
  };
  std::vector<Block> blocks_;
};

}  // namespace omnitune::workflow
