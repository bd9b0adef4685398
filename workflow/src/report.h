#pragma once
// The pipeline's report as a small document (headings, paragraphs, tables, code, figures),
// rendered twice with the same content: report.md with the PNG figures beside it, and a single
// self-contained report.html whose figures are embedded as data URIs (for mailing around).

#include <string>
#include <vector>

namespace omnitune::workflow {

class ReportDocument {
 public:
  void Heading(int level, const std::string& text);
  void Paragraph(const std::string& text);
  /// Columns carry their unit in the header text, e.g. "e_d,max [m]".
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  void Code(const std::string& language, const std::string& text);
  /// `file` relative to the report's folder (a PNG written there).
  void Figure(const std::string& file, const std::string& caption);

  /// The Markdown text; figures as ![caption](file) followed by the caption in italics.
  [[nodiscard]] std::string Markdown() const;
  /// The HTML page; figures read from `folder` / file and embedded as base64 data URIs. A
  /// script sets data-figures-loaded on <body> to "all" at the load event when every image has a
  /// natural width (or to "missing N" when N did not), and data-figures-count to the number of
  /// images, which a headless browser test reads back. Throws
  /// std::runtime_error when a figure cannot be read.
  [[nodiscard]] std::string Html(const std::string& folder) const;
  /// The figure files, in order.
  [[nodiscard]] std::vector<std::string> Figures() const;

 private:
  struct Block {
    enum class Kind { kHeading, kParagraph, kTable, kCode, kFigure } kind;
    int level = 0;
    std::string text, extra;  // heading/paragraph/code text (extra: code language); figure file and caption
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
  };
  std::vector<Block> blocks_;
};

}  // namespace omnitune::workflow
