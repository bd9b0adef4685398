#include "report.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

std::string Cell(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

}  // namespace

void ReportDocument::Heading(int level, const std::string& text) {
  blocks_.push_back({Block::Kind::kHeading, level, text, "", {}, {}});
}
void ReportDocument::Paragraph(const std::string& text) { blocks_.push_back({Block::Kind::kParagraph, 0, text, "", {}, {}}); }
void ReportDocument::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  blocks_.push_back({Block::Kind::kTable, 0, "", "", header, rows});
}
void ReportDocument::Code(const std::string& language, const std::string& text) {
  blocks_.push_back({Block::Kind::kCode, 0, text, language, {}, {}});
}
void ReportDocument::Figure(const std::string& file, const std::string& caption) {
  blocks_.push_back({Block::Kind::kFigure, 0, file, caption, {}, {}});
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
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
       "th{background:#eee}td:first-child,th:first-child{text-align:left}\n"
       "figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-style:italic;"
       "color:#444;margin-top:.3em}\npre{background:#f6f6f6;padding:.6em;overflow-x:auto}\n</style>\n</head>\n"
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
          for (const auto& c : r) h << "<td>" << InlineHtml(c) << "</td>";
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
        h << "<figure><img src=\"data:image/png;base64," << Base64(bytes.str()) << "\" alt=\"" << Escape(ShortLabel(b.extra))
          << "\" data-file=\"" << Escape(b.text) << "\"><figcaption>" << InlineHtml(b.extra)
          << "</figcaption></figure>\n";
        break;
      }
    }
  }
  // Marks the page once every figure has decoded: a headless browser reads the attribute back.
  h << "<script>\nwindow.addEventListener('load',function(){var imgs=Array.prototype.slice.call(document.images);\n"
       "var bad=imgs.filter(function(i){return !(i.complete&&i.naturalWidth>0);}).length;\n"
       "document.body.setAttribute('data-figures-count',String(imgs.length));\n"
       "document.body.setAttribute('data-figures-loaded',bad===0?'all':'missing '+bad);});\n</script>\n</body>\n</html>\n";
  return h.str();
}

}  // namespace omnitune::workflow
