#include "omnitune/common/input_check.h"

#include <algorithm>
#include <filesystem>
#include <sys/stat.h>

#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>

namespace omnitune::common {

namespace {

// Length of the well-formed UTF-8 sequence starting at text[i], or 0 (RFC 3629, table 3-7 of
// the Unicode standard: the second byte's range depends on the first).
std::size_t SequenceAt(std::string_view text, std::size_t i) noexcept {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned char lo = 0x80;
  unsigned char hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;  // no UTF-16 surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;  // at most U+10FFFF
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return n;
}

bool IsControl(unsigned char c) { return c < 0x20 || c == 0x7F; }

std::string Hex(unsigned char c) {
  static constexpr char kDigits[] = "0123456789abcdef";
  return std::string("\\x") + kDigits[c >> 4] + kDigits[c & 0xF];
}

std::string Located(const std::string& path, const YAML::Mark& mark) {
  if (mark.line < 0) return path;
  return path + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

std::string Child(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

}  // namespace

std::size_t FirstBadUtf8(std::string_view text) noexcept {
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t n = SequenceAt(text, i);
    if (n == 0) return i;
    i += n;
  }
  return std::string_view::npos;
}

bool IsUtf8(std::string_view text) noexcept { return FirstBadUtf8(text) == std::string_view::npos; }

std::string Excerpt(std::string_view text, std::size_t max_bytes) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t n = SequenceAt(text, i);
    const auto c = static_cast<unsigned char>(text[i]);
    const std::string piece =
        n == 0 || (n == 1 && IsControl(c)) ? Hex(c) : std::string(text.substr(i, n));
    if (out.size() + piece.size() > max_bytes) break;
    out += piece;
    i += n == 0 ? 1 : n;
  }
  if (i < text.size()) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

void CheckPath(const std::string& path, const std::string& what) {
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument((what.empty() ? "" : what + ": ") + "path '" + Excerpt(path) + "' " + why);
  };
  if (path.empty()) fail("is empty, expected a file or folder name");
  const std::size_t bad = FirstBadUtf8(path);
  if (bad != std::string::npos) {
    fail("is not valid UTF-8 (byte " + std::to_string(bad + 1) + "), expected a UTF-8 path");
  }
  for (const char ch : path) {
    if (IsControl(static_cast<unsigned char>(ch))) fail("contains a control character");
  }
  if (path.size() > kMaxPathBytes) {
    fail("is " + std::to_string(path.size()) + " bytes long, expected at most " +
         std::to_string(kMaxPathBytes));
  }
  std::size_t start = 0;
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    if (end - start > kMaxNameBytes) {
      fail("has a component of " + std::to_string(end - start) + " bytes ('" +
           Excerpt(path.substr(start, end - start), 20) + "'), expected at most " +
           std::to_string(kMaxNameBytes));
    }
    start = end + 1;
  }
}

void CheckYamlDocument(const YAML::Node& root, const std::string& path) {
  struct Item {
    YAML::Node node;
    std::string key;
    int depth;
  };
  std::vector<Item> stack;
  stack.push_back({root, "", 0});
  std::size_t visited = 0;
  while (!stack.empty()) {
    Item item = std::move(stack.back());
    stack.pop_back();
    const YAML::Node& node = item.node;
    const auto fail = [&](const YAML::Node& at, const std::string& key, const std::string& why) {
      throw std::invalid_argument(Located(path, at.Mark()) + ": " +
                                  (key.empty() ? std::string("document") : key) + ": " + why);
    };
    if (++visited > kMaxYamlNodes) {
      fail(node, item.key, "more than " + std::to_string(kMaxYamlNodes) +
                               " values (aliases expanding?), expected a small document");
    }
    if (item.depth > kMaxDocumentDepth) {
      fail(node, item.key, "nested deeper than " + std::to_string(kMaxDocumentDepth) + " levels");
    }
    if (node.IsScalar()) {
      const std::size_t bad = FirstBadUtf8(node.Scalar());
      if (bad != std::string::npos) {
        fail(node, item.key, "'" + Excerpt(node.Scalar()) + "' is not valid UTF-8 (byte " +
                                 std::to_string(bad + 1) + "), expected UTF-8 text");
      }
    } else if (node.IsSequence()) {
      for (std::size_t i = node.size(); i-- > 0;) {
        stack.push_back({node[i], item.key + "[" + std::to_string(i) + "]", item.depth + 1});
      }
    } else if (node.IsMap()) {
      std::unordered_map<std::string, int> first_line;
      std::vector<Item> children;
      for (const auto& kv : node) {
        const YAML::Node& key = kv.first;
        // Readers take keys as names: a list, a mapping or nothing as a key is refused here.
        if (!key.IsScalar()) {
          fail(key.Mark().line >= 0 ? key : node, item.key,
               std::string("found a key that is ") +
                   (key.IsSequence() ? "a list" : key.IsMap() ? "a mapping" : "empty") +
                   ", expected a name");
        }
        const std::string& name = key.Scalar();
        if (!IsUtf8(name)) {
          fail(key, item.key, "key '" + Excerpt(name) + "' is not valid UTF-8, expected UTF-8 text");
        }
        const auto [it, fresh] = first_line.emplace(name, key.Mark().line + 1);
        if (!fresh) {
          fail(key, Child(item.key, Excerpt(name)),
               "duplicate key (first at line " + std::to_string(it->second) + "), expected each key once");
        }
        children.push_back({kv.second, Child(item.key, Excerpt(name)), item.depth + 1});
      }
      for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back(std::move(*it));
    }
  }
}

namespace {

struct InputFile {
  dev_t device;
  ino_t inode;
  std::string path;
};

std::mutex& InputsMutex() {
  static std::mutex m;
  return m;
}

std::vector<InputFile>& Inputs() {
  static std::vector<InputFile> inputs;
  return inputs;
}

}  // namespace

void NoteInputFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return;
  const std::lock_guard<std::mutex> lock(InputsMutex());
  for (const InputFile& f : Inputs()) {
    if (f.device == st.st_dev && f.inode == st.st_ino) return;
  }
  Inputs().push_back({st.st_dev, st.st_ino, path});
}

std::string InputFileAt(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  const std::lock_guard<std::mutex> lock(InputsMutex());
  for (const InputFile& f : Inputs()) {
    if (f.device == st.st_dev && f.inode == st.st_ino) return f.path;
  }
  return "";
}

void RequireRegularFile(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::is_regular_file(status)) return;
  const std::string name = Excerpt(path, 200);
  if (fs::is_directory(status)) throw std::invalid_argument(name + ": is a folder, expected a file (the " + what + ")");
  if (!fs::exists(status)) throw std::invalid_argument(name + ": " + what + " not found or not readable");
  const char* kind = fs::is_fifo(status)             ? "a FIFO (named pipe)"
                     : fs::is_character_file(status) ? "a character device"
                     : fs::is_block_file(status)     ? "a block device"
                     : fs::is_socket(status)         ? "a socket"
                                                     : "not a regular file";
  throw std::invalid_argument(name + ": is " + std::string(kind) + ", expected a regular file (the " + what + ")");
}

std::string ReadTextFile(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  RequireRegularFile(path, what);
  std::error_code size_error;
  const std::uintmax_t size = std::filesystem::file_size(path, size_error);
  if (!size_error && size > max_bytes) {
    throw std::invalid_argument(path + ": " + std::to_string(size) + " bytes, expected a " + what + " of at most " +
                                std::to_string(max_bytes >> 20) + " MB (is it the right file?)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": " + what + " not found or not readable");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::invalid_argument(path + ": read error in the " + what);
  NoteInputFile(path);
  return std::move(text).str();
}

namespace {

// Where the second document of a YAML stream holds something (not an empty or null document):
// thrown by SecondDocumentFinder as soon as the parser reaches it, so that neither the second
// document nor anything after it is parsed further.
struct SecondDocument {
  YAML::Mark mark;
};

// A document that starts where the last one started: yaml-cpp's parser does not consume a stray
// token there (a "," outside any flow collection) and would report empty documents forever.
struct StuckParser {
  YAML::Mark mark;
};

// Events of a YAML stream, of which only the first content of a later document matters.
class SecondDocumentFinder final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (documents_ > 0 && mark.pos == last_start_) throw StuckParser{mark};
    last_start_ = mark.pos;
    ++documents_;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& /*mark*/, YAML::anchor_t /*anchor*/) override {}
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t /*anchor*/) override { Content(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t /*anchor*/,
                const std::string& /*value*/) override {
    Content(mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t /*anchor*/,
                       YAML::EmitterStyle::value /*style*/) override {
    Content(mark);
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& mark, const std::string& /*tag*/, YAML::anchor_t /*anchor*/,
                  YAML::EmitterStyle::value /*style*/) override {
    Content(mark);
  }
  void OnMapEnd() override {}

 private:
  void Content(const YAML::Mark& mark) const {
    if (documents_ > 1) throw SecondDocument{mark};
  }
  int documents_ = 0;
  int last_start_ = -1;
};

// YAML::Load reads the first document of a stream and drops the rest without a word: a second
// document (after "---", or content after "...") is refused where its content starts. The scan
// walks the first document as events (no nodes built) and stops at the second one's first
// content; a later document that is empty or null is harmless and passes.
void RefuseASecondDocument(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  SecondDocumentFinder finder;
  try {
    while (parser.HandleNextDocument(finder)) {
    }
  } catch (const SecondDocument& second) {
    throw std::invalid_argument(path + ":" + std::to_string(second.mark.line + 1) + ":" +
                                std::to_string(second.mark.column + 1) +
                                ": a second YAML document, expected one document per file (it would be ignored)");
  } catch (const StuckParser& stuck) {
    const std::size_t at = std::min(text.size(), static_cast<std::size_t>(std::max(stuck.mark.pos, 0)));
    throw std::invalid_argument(path + ":" + std::to_string(stuck.mark.line + 1) + ":" +
                                std::to_string(stuck.mark.column + 1) + ": YAML syntax error: unexpected '" +
                                Excerpt(std::string_view(text).substr(at, 1), 20) + "'");
  }
}

}  // namespace

namespace {

bool IsKeyCharacter(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
         c == '[' || c == ']';
}

// The node at a dotted key with list indices ("a.b[2].c") under root, or an undefined node.
// YAML::Node's operator= writes through to the node it refers to, hence reset() to move on.
YAML::Node NodeAtKey(const YAML::Node& root, std::string_view key) {
  YAML::Node at;
  at.reset(root);
  std::size_t i = 0;
  while (i < key.size()) {
    if (key[i] == '[') {
      const std::size_t close = key.find(']', i);
      if (close == std::string_view::npos || close == i + 1 || close - i > 10 || !at.IsSequence()) return {};
      std::size_t index = 0;
      for (std::size_t k = i + 1; k < close; ++k) {
        if (key[k] < '0' || key[k] > '9') return {};
        index = index * 10 + static_cast<std::size_t>(key[k] - '0');
      }
      if (index >= at.size()) return {};
      const YAML::Node next = at[index];
      at.reset(next);
      i = close + 1;
    } else {
      if (key[i] == '.') ++i;
      std::size_t end = i;
      while (end < key.size() && key[end] != '.' && key[end] != '[') ++end;
      if (end == i || !at.IsMap()) return {};
      const YAML::Node next = at[std::string(key.substr(i, end - i))];
      if (!next.IsDefined()) return {};
      at.reset(next);
      i = end;
    }
  }
  return at;
}

}  // namespace

std::string LocatedByLeadingKey(const YAML::Node& root, const std::string& path, const std::string& message) {
  std::size_t n = 0;
  while (n < message.size() && n < 200 && IsKeyCharacter(message[n])) ++n;
  if (n > 0 && n < message.size() && (message[n] == ':' || message[n] == ' ')) {
    try {
      const YAML::Node node = NodeAtKey(root, std::string_view(message).substr(0, n));
      const YAML::Mark mark = node.IsDefined() ? node.Mark() : YAML::Mark::null_mark();
      if (mark.line >= 0) {
        return path + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1) + ": " + message;
      }
    } catch (const YAML::Exception&) {
      // no location then
    }
  }
  return path + ": " + message;
}

YAML::Node LoadYamlText(std::string_view text, const std::string& path, const std::string& what) {
  YAML::Node root;
  try {
    const std::string copy(text);
    root = YAML::Load(copy);
    RefuseASecondDocument(copy, path);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp stops at its own depth limit with the message "bad file"; say what it means.
    throw std::invalid_argument(path + ":" + std::to_string(e.mark.line + 1) + ":" +
                                std::to_string(e.mark.column + 1) + ": YAML nested deeper than " +
                                std::to_string(kMaxDocumentDepth) + " levels (the reader gave up at level " +
                                std::to_string(e.depth()) + "), expected a flatter " + what);
  } catch (const YAML::ParserException& e) {
    throw std::invalid_argument(path + ":" + std::to_string(e.mark.line + 1) + ":" +
                                std::to_string(e.mark.column + 1) +
                                ": YAML syntax error: " + Excerpt(e.msg, 200));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ": cannot read " + what + ": " + Excerpt(e.what(), 200));
  }
  CheckYamlDocument(root, path);
  return root;
}

YAML::Node LoadYamlFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::invalid_argument(path + ": is a folder, expected a " + what + " (YAML file)");
  }
  return LoadYamlText(ReadTextFile(path, what), path, what);
}

namespace {

// json::parse over a stream or a character range, every error as std::invalid_argument.
template <typename Input>
nlohmann::json ParseJsonFrom(Input&& input, const std::string& path) {
  using nlohmann::json;
  struct TooDeep {};
  const json::parser_callback_t limit = [](int depth, json::parse_event_t, json&) {
    if (depth > kMaxDocumentDepth) throw TooDeep{};
    return true;
  };
  try {
    return json::parse(std::forward<Input>(input), limit);
  } catch (const TooDeep&) {
    throw std::invalid_argument(path + ": JSON nested deeper than " +
                                std::to_string(kMaxDocumentDepth) + " levels, expected a small document");
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(path + ": not valid JSON at byte " + std::to_string(e.byte) + ": " +
                                Excerpt(e.what(), 200));
  } catch (const json::exception& e) {
    // out_of_range.406: a number beyond the range of a double (1e309).
    throw std::invalid_argument(path + ": not valid JSON: " + Excerpt(e.what(), 200) +
                                " (numbers must be finite doubles)");
  }
}

}  // namespace

nlohmann::json ParseJson(std::istream& in, const std::string& path) { return ParseJsonFrom(in, path); }

nlohmann::json ParseJsonText(std::string_view text, const std::string& path) {
  return ParseJsonFrom(text, path);
}

nlohmann::json ReadJsonFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::invalid_argument(path + ": is a folder, expected a JSON file");
  }
  if (!std::filesystem::exists(path, ec)) throw std::invalid_argument(path + ": cannot open file");
  // Read whole first: a read error (EIO from /proc/self/mem) is then a located message, where
  // parsing the stream let the stream buffer's exception escape.
  // Shard documents of a large Monte-Carlo run are bigger than a configuration: 1 GB.
  return ParseJsonText(ReadTextFile(path, "JSON document", std::uintmax_t{1} << 30), path);
}

std::string Describe(const nlohmann::json& value) {
  if (value.is_array()) return "a list of " + std::to_string(value.size());
  if (value.is_object()) return "an object";
  if (value.is_string()) return "\"" + Excerpt(value.get_ref<const std::string&>()) + "\"";
  return Excerpt(value.dump());
}

std::string DumpJson(const nlohmann::json& doc, int indent) {
  return doc.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace omnitune::common
