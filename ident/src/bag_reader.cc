#include "omnitune/ident/bag_reader.h"

#include <bzlib.h>
#include <lz4frame.h>

#include "omnitune/common/input_check.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace omnitune::ident {

namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::size_t kMagicSize = sizeof kMagic - 1;

// Record op codes (bag format 2.0).
constexpr std::uint8_t kOpMessage = 0x02, kOpBagHeader = 0x03, kOpChunk = 0x05, kOpConnection = 0x07;

[[noreturn]] void Fail(const std::string& path, const std::string& what) { throw std::invalid_argument(path + ": " + what); }

// Longest fixed-length array a message definition may declare.
constexpr long kMaxFixedArray = 1'000'000;
// Saturation of MinBytes: beyond any message a bag can hold.
constexpr std::size_t kMaxMessageBytes = std::size_t{1} << 40;

struct Buffer {
  const unsigned char* data = nullptr;
  std::size_t size = 0;
};

std::uint32_t U32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 | static_cast<std::uint32_t>(p[2]) << 16 |
         static_cast<std::uint32_t>(p[3]) << 24;
}

std::uint64_t U64(const unsigned char* p) { return static_cast<std::uint64_t>(U32(p)) | static_cast<std::uint64_t>(U32(p + 4)) << 32; }

using HeaderFields = std::map<std::string, std::string>;

struct Record {
  HeaderFields header;
  Buffer data;
  std::size_t offset = 0;  // byte offset of the record in the file
};

// "name=value" fields, each behind its uint32 length.
HeaderFields ParseFields(const std::string& path, Buffer b, std::size_t offset, const char* what) {
  HeaderFields out;
  for (std::size_t k = 0; k < b.size;) {
    if (b.size - k < 4) Fail(path, "malformed " + std::string(what) + " at byte " + std::to_string(offset + k));
    const std::uint32_t len = U32(b.data + k);
    k += 4;
    if (len > b.size - k) Fail(path, "malformed " + std::string(what) + " at byte " + std::to_string(offset + k));
    const std::string field(reinterpret_cast<const char*>(b.data + k), len);
    const std::size_t eq = field.find('=');
    if (eq == std::string::npos) Fail(path, "malformed " + std::string(what) + " field at byte " + std::to_string(offset + k));
    out[field.substr(0, eq)] = field.substr(eq + 1);
    k += len;
  }
  return out;
}

// The records of `b` (the file after its magic line, or a chunk's data).
std::vector<Record> Records(const std::string& path, Buffer b, std::size_t base, std::size_t file_size) {
  std::vector<Record> out;
  const auto truncated = [&](std::size_t at, std::size_t need, std::size_t have) {
    Fail(path, "truncated bag: the record at byte " + std::to_string(base + at) + " needs " + std::to_string(need) +
                   " more bytes, the " + (base == kMagicSize ? "file" : "chunk") + " has " + std::to_string(have) +
                   " (file size " + std::to_string(file_size) + " bytes)");
  };
  for (std::size_t k = 0; k < b.size;) {
    Record r;
    r.offset = base + k;
    if (b.size - k < 4) truncated(k, 4, b.size - k);
    const std::uint32_t header_len = U32(b.data + k);
    if (header_len > b.size - k - 4) truncated(k, header_len + 4, b.size - k);
    r.header = ParseFields(path, {b.data + k + 4, header_len}, base + k + 4, "record header");
    std::size_t at = k + 4 + header_len;
    if (b.size - at < 4) truncated(k, header_len + 8, b.size - k);
    const std::uint32_t data_len = U32(b.data + at);
    at += 4;
    if (data_len > b.size - at) truncated(k, header_len + 8 + data_len, b.size - k);
    r.data = {b.data + at, data_len};
    if (!r.header.count("op") || r.header["op"].size() != 1) {
      Fail(path, "malformed record at byte " + std::to_string(r.offset) + ": no op field");
    }
    out.push_back(std::move(r));
    k = at + data_len;
  }
  return out;
}

std::uint8_t Op(const Record& r) { return static_cast<std::uint8_t>(r.header.at("op")[0]); }

std::uint32_t FieldU32(const std::string& path, const Record& r, const char* name) {
  const auto it = r.header.find(name);
  if (it == r.header.end() || it->second.size() != 4) {
    Fail(path, "malformed record at byte " + std::to_string(r.offset) + ": field '" + name + "' missing");
  }
  return U32(reinterpret_cast<const unsigned char*>(it->second.data()));
}

// ---- message definitions -------------------------------------------------------------------

struct MsgField {
  std::string type;  // primitive, or a full "pkg/Type"
  std::string name;
  long array = -1;   // -1: not an array; 0: variable length; N: fixed length
};

using MsgTypes = std::map<std::string, std::vector<MsgField>>;

const std::map<std::string, int>& PrimitiveSizes() {
  static const std::map<std::string, int> sizes = {
      {"bool", 1},    {"int8", 1},    {"uint8", 1},   {"byte", 1},    {"char", 1},    {"int16", 2},
      {"uint16", 2},  {"int32", 4},   {"uint32", 4},  {"int64", 8},   {"uint64", 8},  {"float32", 4},
      {"float64", 8}, {"time", 8},    {"duration", 8}, {"string", 0}};
  return sizes;
}

bool IsPrimitive(const std::string& t) { return PrimitiveSizes().count(t) > 0; }

std::string Package(const std::string& type) {
  const std::size_t slash = type.find('/');
  return slash == std::string::npos ? "" : type.substr(0, slash);
}

MsgTypes ParseDefinitions(const std::string& path, const std::string& main_type, const std::string& text) {
  MsgTypes types;
  std::string current = main_type;
  std::vector<MsgField>* fields = &types[current];
  std::set<std::pair<std::string, std::string>> seen;  // (type, field) pairs defined so far
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string type, name;
    if (!(words >> type)) continue;
    if (type.size() >= 3 && type.find_first_not_of('=') == std::string::npos) continue;  // section separator
    if (type == "MSG:") {
      words >> current;
      fields = &types[current];
      continue;
    }
    if (!(words >> name)) Fail(path, "message definition of " + current + ": found '" + line + "', expected 'type name'");
    if (name.find('=') != std::string::npos || line.find('=') != std::string::npos) continue;  // a constant
    MsgField f;
    f.name = name;
    const std::size_t bracket = type.find('[');
    if (bracket != std::string::npos) {
      // "T[]" (variable length) or "T[N]" with 1 <= N <= kMaxFixedArray, nothing else.
      const std::string n = type.substr(bracket + 1, type.size() - bracket - 1);
      long size = 0;
      const bool closed = !n.empty() && n.back() == ']';
      const std::string digits = closed ? n.substr(0, n.size() - 1) : n;
      bool ok = closed && digits.size() <= 7 && digits.find_first_not_of("0123456789") == std::string::npos;
      if (ok && !digits.empty()) {
        size = std::stol(digits);  // at most 7 digits: no overflow
        ok = size >= 1 && size <= kMaxFixedArray;
      }
      if (!ok) {
        Fail(path, "message definition of " + common::Excerpt(current) + ": field '" + common::Excerpt(name) +
                       "': found the type '" + common::Excerpt(type) + "', expected T[] or T[N] with N in [1, " +
                       std::to_string(kMaxFixedArray) + "]");
      }
      f.array = size;
      type.resize(bracket);
    }
    if (!seen.insert({current, name}).second) {
      Fail(path, "message definition of " + common::Excerpt(current) + ": field '" + common::Excerpt(name) +
                     "' defined twice, expected each field once");
    }
    if (type == "Header") {
      type = "std_msgs/Header";
    } else if (!IsPrimitive(type) && type.find('/') == std::string::npos) {
      type = Package(current) + "/" + type;
    }
    f.type = type;
    fields->push_back(f);
  }
  return types;
}

// The numeric leaves of a type, with `[]` for arrays: the list shown when a path is wrong. The
// walk is bounded (kMaxLeafVisits types entered, kMaxLeaves listed, then "..."): a definition whose
// types share field types can name exponentially many paths (16 types of 6 fields: 6^16).
constexpr std::size_t kMaxLeafVisits = 20000;
constexpr std::size_t kMaxLeaves = 200;

void Leaves(const MsgTypes& types, const std::string& type, const std::string& prefix, std::vector<std::string>* out,
            std::size_t* visits, int depth = 0) {
  const auto it = types.find(type);
  if (it == types.end() || depth > 16) return;
  if (++*visits > kMaxLeafVisits || out->size() >= kMaxLeaves) {
    if (out->empty() || out->back() != "...") out->push_back("...");
    return;
  }
  for (const MsgField& f : it->second) {
    if (!out->empty() && out->back() == "...") return;
    const std::string name = prefix + f.name + (f.array >= 0 ? "[]" : "");
    if (f.type == "string") continue;
    if (IsPrimitive(f.type)) {
      out->push_back(name);
    } else {
      Leaves(types, f.type, name + ".", out, visits, depth + 1);
    }
  }
}

// ---- generic decoding ----------------------------------------------------------------------

// The fewest bytes a value of `type` takes in a message (a string or a variable-length array at
// least its 4-byte length), saturated at kMaxMessageBytes; memoised, since types may share
// field types many times over. Types deeper than the decoder goes count as 0 (it refuses them).
std::size_t MinBytes(const MsgTypes& types, const std::string& type, std::map<std::string, std::size_t>* memo,
                     int depth = 0) {
  const auto& primitives = PrimitiveSizes();
  if (const auto p = primitives.find(type); p != primitives.end()) return p->second == 0 ? 4 : static_cast<std::size_t>(p->second);
  if (const auto m = memo->find(type); m != memo->end()) return m->second;
  const auto it = types.find(type);
  if (it == types.end() || depth > 32) return 0;
  std::size_t total = 0;
  for (const MsgField& f : it->second) {
    std::size_t one = f.array == 0 ? 4 : MinBytes(types, f.type, memo, depth + 1);
    if (f.array > 0) one = std::min(kMaxMessageBytes, one * static_cast<std::size_t>(f.array));
    total = std::min(kMaxMessageBytes, total + one);
  }
  (*memo)[type] = total;
  return total;
}

struct Decoder {
  const std::string& path;
  const MsgTypes& types;
  Buffer b;
  std::size_t pos = 0;
  std::size_t message = 0;  // 1-based, for messages
  std::map<std::string, double>* out;
  std::map<std::string, std::size_t>* min_bytes;  // MinBytes' memo, shared by the messages
  // Nested values entered so far and the most allowed for the whole bag: a definition whose types
  // share field types without bytes to read (types of no fields) expands without consuming the
  // message, so the walk, not the data, is what is bounded.
  std::size_t* visits;
  std::size_t max_visits;

  const unsigned char* Take(std::size_t n) {
    if (n > b.size - pos) {
      Fail(path, "message " + std::to_string(message) + " is shorter than its definition (needs " + std::to_string(n) +
                     " more bytes at offset " + std::to_string(pos) + " of " + std::to_string(b.size) + ")");
    }
    const unsigned char* p = b.data + pos;
    pos += n;
    return p;
  }

  double Primitive(const std::string& t) {
    if (t == "float64") {
      const std::uint64_t bits = U64(Take(8));
      double x;
      std::memcpy(&x, &bits, 8);
      return x;
    }
    if (t == "float32") {
      const std::uint32_t bits = U32(Take(4));
      float x;
      std::memcpy(&x, &bits, 4);
      return static_cast<double>(x);
    }
    if (t == "time" || t == "duration") {
      const unsigned char* p = Take(8);
      const double sec = t == "time" ? static_cast<double>(U32(p)) : static_cast<double>(static_cast<std::int32_t>(U32(p)));
      const double nsec = t == "time" ? static_cast<double>(U32(p + 4)) : static_cast<double>(static_cast<std::int32_t>(U32(p + 4)));
      return sec + nsec * 1e-9;
    }
    if (t == "int64") return static_cast<double>(static_cast<std::int64_t>(U64(Take(8))));
    if (t == "uint64") return static_cast<double>(U64(Take(8)));
    if (t == "int32") return static_cast<double>(static_cast<std::int32_t>(U32(Take(4))));
    if (t == "uint32") return static_cast<double>(U32(Take(4)));
    if (t == "int16" || t == "uint16") {
      const unsigned char* p = Take(2);
      const auto u = static_cast<std::uint16_t>(p[0] | p[1] << 8);
      return t == "int16" ? static_cast<double>(static_cast<std::int16_t>(u)) : static_cast<double>(u);
    }
    const unsigned char* p = Take(1);
    return t == "int8" ? static_cast<double>(static_cast<std::int8_t>(p[0])) : static_cast<double>(p[0]);
  }

  void Value(const std::string& type, const std::string& name, int depth) {
    if (type == "string") {
      (void)Take(U32(Take(4)));
    } else if (IsPrimitive(type)) {
      (*out)[name] = Primitive(type);
    } else {
      Message(type, name + ".", depth + 1);
    }
  }

  void Message(const std::string& type, const std::string& prefix, int depth = 0) {
    const auto it = types.find(type);
    if (it == types.end()) Fail(path, "the bag's message definitions lack " + type);
    if (depth > 32) Fail(path, "message definition of " + type + " nests too deep");
    if (++*visits > max_visits) {
      Fail(path, "message " + std::to_string(message) + ": the definition of " + common::Excerpt(type) +
                     " expands to more than " + std::to_string(max_visits) +
                     " nested values, more than the bag's bytes can hold; expected a definition its messages fill");
    }
    for (const MsgField& f : it->second) {
      if (f.array < 0) {
        Value(f.type, prefix + f.name, depth);
        continue;
      }
      const std::size_t n = f.array == 0 ? U32(Take(4)) : static_cast<std::size_t>(f.array);
      const std::size_t each = MinBytes(types, f.type, min_bytes);
      if (each == 0) {
        // Elements of a type without fields: nothing to read, however many (2^32 of them would
        // otherwise be a loop of 2^32 turns); the depth check still applies.
        if (n > 0) Value(f.type, prefix + f.name + "[0]", depth);
        continue;
      }
      if (n > (b.size - pos) / each) {
        Fail(path, "message " + std::to_string(message) + " is shorter than its definition: the array " + prefix +
                       f.name + " of " + std::to_string(n) + " elements needs at least " + std::to_string(each) +
                       " bytes each, and " + std::to_string(b.size - pos) + " bytes are left");
      }
      for (std::size_t i = 0; i < n; ++i) Value(f.type, prefix + f.name + "[" + std::to_string(i) + "]", depth);
    }
  }
};

std::vector<unsigned char> Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot open the bag");
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct Connection {
  std::string topic, type, definition;
};

// Every record of the bag, chunks opened, with the connections found on the way.
struct Bag {
  std::vector<unsigned char> bytes;
  std::vector<std::vector<unsigned char>> decompressed;  // the compressed chunks' data (records point here)
  std::map<std::uint32_t, Connection> connections;
  std::vector<Record> messages;
};

// The data of a bz2- or lz4-compressed chunk (rosbag record --bz2 / --lz4). The chunk header's
// `size` is the uncompressed size: it must be what comes out, and the bag's chunks together may
// not unpack to more than kMaxUnpackedBytes nor to more than kMaxUnpackRatio times the file, so a
// small file cannot claim gigabytes.
constexpr std::size_t kMaxUnpackedBytes = std::size_t{4} << 30;
constexpr std::size_t kMaxUnpackRatio = 200;

std::vector<unsigned char> Decompress(const std::string& path, const Record& r, const std::string& compression,
                                      std::size_t file_size, std::size_t* total) {
  const std::string at = "chunk at byte " + std::to_string(r.offset);
  if (compression != "bz2" && compression != "lz4") {
    Fail(path, at + " is compressed with '" + compression + "', expected none, bz2 or lz4");
  }
  const std::size_t declared = FieldU32(path, r, "size");
  const std::size_t budget = std::min(kMaxUnpackedBytes, kMaxUnpackRatio * std::max<std::size_t>(file_size, 4096));
  if (declared > budget - std::min(budget, *total)) {
    Fail(path, at + " would unpack to " + std::to_string(declared) + " bytes, more than the bag's bound of " +
                   std::to_string(budget) + " bytes in all (" + std::to_string(kMaxUnpackRatio) +
                   " times the file, at most 4 GiB)");
  }
  *total += declared;
  std::vector<unsigned char> out(declared);
  std::size_t produced = 0;
  if (compression == "bz2") {
    unsigned int length = static_cast<unsigned int>(declared);
    // libbz2 takes the source as char* but only reads it.
    char* in = const_cast<char*>(reinterpret_cast<const char*>(r.data.data));
    const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out.data()), &length, in,
                                              static_cast<unsigned int>(r.data.size), 0, 0);
    if (rc != BZ_OK) {
      Fail(path, at + ": bz2 data that does not decompress (" +
                     (rc == BZ_OUTBUFF_FULL ? std::string("larger than its declared size ") + std::to_string(declared)
                                            : "error " + std::to_string(rc)) +
                     ")");
    }
    produced = length;
  } else {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) Fail(path, at + ": cannot start lz4");
    std::size_t in_at = 0;
    bool done = false;
    while (!done) {
      std::size_t out_size = declared - produced, in_size = r.data.size - in_at;
      const std::size_t hint = LZ4F_decompress(ctx, out.data() + produced, &out_size, r.data.data + in_at, &in_size, nullptr);
      if (LZ4F_isError(hint)) {
        const std::string why = LZ4F_getErrorName(hint);
        LZ4F_freeDecompressionContext(ctx);
        Fail(path, at + ": lz4 data that does not decompress (" + why + ")");
      }
      produced += out_size;
      in_at += in_size;
      done = hint == 0;
      if (!done && in_size == 0 && out_size == 0) {
        LZ4F_freeDecompressionContext(ctx);
        Fail(path, at + ": lz4 data cut short or larger than its declared size " + std::to_string(declared));
      }
    }
    LZ4F_freeDecompressionContext(ctx);
  }
  if (produced != declared) {
    Fail(path, at + ": unpacks to " + std::to_string(produced) + " bytes, its header says " + std::to_string(declared));
  }
  return out;
}

Bag Open(std::vector<unsigned char> bytes, const std::string& path) {
  Bag bag;
  std::size_t decompressed_total = 0;
  bag.bytes = std::move(bytes);
  const std::size_t size = bag.bytes.size();
  if (size < kMagicSize || std::memcmp(bag.bytes.data(), kMagic, kMagicSize) != 0) {
    Fail(path, "not a ROS bag version 2.0 (expected the first line '#ROSBAG V2.0')");
  }
  const Buffer all{bag.bytes.data() + kMagicSize, size - kMagicSize};
  for (const Record& r : Records(path, all, kMagicSize, size)) {
    const std::uint8_t op = Op(r);
    if (op == kOpBagHeader) {
      const auto it = r.header.find("index_pos");
      if (it != r.header.end() && it->second.size() == 8) {
        const std::uint64_t index = U64(reinterpret_cast<const unsigned char*>(it->second.data()));
        if (index > size) {
          Fail(path, "truncated bag: its index starts at byte " + std::to_string(index) + " but the file has " +
                         std::to_string(size) + " bytes");
        }
      }
    } else if (op == kOpChunk) {
      const std::string compression = r.header.count("compression") ? r.header.at("compression") : "none";
      Buffer data = r.data;
      std::size_t inner_base = static_cast<std::size_t>(r.data.data - bag.bytes.data());
      if (compression != "none") {
        bag.decompressed.push_back(Decompress(path, r, compression, size, &decompressed_total));
        data = Buffer{bag.decompressed.back().data(), bag.decompressed.back().size()};
        inner_base = r.offset;  // messages about the records inside name the chunk's byte
      }
      for (Record& inner : Records(path, data, inner_base, size)) {
        if (Op(inner) == kOpMessage) {
          bag.messages.push_back(std::move(inner));
        } else if (Op(inner) == kOpConnection) {
          const std::uint32_t conn = FieldU32(path, inner, "conn");
          const HeaderFields h = ParseFields(path, inner.data, inner.offset, "connection header");
          Connection c;
          c.topic = inner.header.count("topic") ? inner.header.at("topic") : (h.count("topic") ? h.at("topic") : "");
          c.type = h.count("type") ? h.at("type") : "";
          c.definition = h.count("message_definition") ? h.at("message_definition") : "";
          bag.connections[conn] = c;
        }
      }
    } else if (op == kOpConnection && !bag.connections.count(FieldU32(path, r, "conn"))) {
      const HeaderFields h = ParseFields(path, r.data, r.offset, "connection header");
      Connection c;
      c.topic = r.header.count("topic") ? r.header.at("topic") : "";
      c.type = h.count("type") ? h.at("type") : "";
      c.definition = h.count("message_definition") ? h.at("message_definition") : "";
      bag.connections[FieldU32(path, r, "conn")] = c;
    }
  }
  return bag;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

bool IsBagFile(const std::string& path) { return path.size() > 4 && path.compare(path.size() - 4, 4, ".bag") == 0; }

std::vector<std::string> ListBagTopics(const std::string& path) {
  const Bag bag = Open(Slurp(path), path);
  std::set<std::string> topics;
  for (const auto& [id, c] : bag.connections) topics.insert(c.topic + " (" + c.type + ")");
  return {topics.begin(), topics.end()};
}

CsvTable ReadBag(const std::string& path, const BagOptions& options) {
  return ReadBagBytes(Slurp(path), path, options);
}

namespace {

CsvTable ReadTopic(const Bag& bag, const std::string& path, const BagOptions& options);

// The rows of `rows` with the columns of `other` interpolated at their times (see BagJoin).
CsvTable JoinByTime(const CsvTable& rows, const CsvTable& other, const BagJoin& join, const std::string& path) {
  const auto column = [&](const CsvTable& t, const std::string& name, const std::string& what) -> std::size_t {
    for (std::size_t c = 0; c < t.names.size(); ++c) {
      if (t.names[c] == name) return c;
    }
    throw std::invalid_argument((join.where.empty() ? path : join.where) + ": read.join: " + what + " '" + name +
                                "' is not one of its fields, expected the field that holds the time (header.stamp)");
  };
  const std::size_t on = column(rows, join.on, "the rows' time");
  const std::size_t at = column(other, join.time, "time");
  const std::vector<double>& tb = other.columns[at];
  for (std::size_t j = 1; j < tb.size(); ++j) {
    if (!(tb[j] >= tb[j - 1])) {
      throw std::invalid_argument(path + ": message " + std::to_string(j + 1) + " of " + join.topic + ": time " +
                                  std::to_string(tb[j]) + " s goes back (previous " + std::to_string(tb[j - 1]) +
                                  " s), expected stamps in order to join by time");
    }
  }
  for (const std::string& name : other.names) {
    for (const std::string& mine : rows.names) {
      if (name == mine) {
        throw std::invalid_argument((join.where.empty() ? path : join.where) + ": read.join.fields." + name +
                                    ": the rows have a column of that name, expected names of their own");
      }
    }
  }
  CsvTable out;
  out.path = rows.path;
  out.names = rows.names;
  out.names.insert(out.names.end(), other.names.begin(), other.names.end());
  out.columns.assign(out.names.size(), {});
  std::size_t j = 0;
  for (std::size_t r = 0; r < rows.rows(); ++r) {
    const double t = rows.columns[on][r];
    if (tb.empty() || !(t >= tb.front() && t <= tb.back())) continue;
    while (j + 1 < tb.size() && tb[j + 1] < t) ++j;
    const std::size_t k = std::min(j + 1, tb.size() - 1);
    const double span = tb[k] - tb[j];
    const double f = span > 0.0 ? (t - tb[j]) / span : 0.0;
    for (std::size_t c = 0; c < rows.names.size(); ++c) out.columns[c].push_back(rows.columns[c][r]);
    for (std::size_t c = 0; c < other.names.size(); ++c) {
      const std::vector<double>& v = other.columns[c];
      out.columns[rows.names.size() + c].push_back(v[j] + f * (v[k] - v[j]));
    }
    out.AddRow(rows.line(r));
  }
  if (out.rows() == 0) {
    throw std::invalid_argument(path + ": read.join: no message of " + join.topic + " overlaps the rows in time, expected " +
                                "the two topics recorded together");
  }
  return out;
}

}  // namespace

CsvTable ReadBagBytes(std::vector<unsigned char> bytes, const std::string& path, const BagOptions& options) {
  const Bag bag = Open(std::move(bytes), path);
  CsvTable table = ReadTopic(bag, path, options);
  for (const BagJoin& join : options.join) {
    BagOptions second;
    second.topic = join.topic;
    second.fields = join.fields;
    second.where = join.where;
    second.field_where = join.field_where;
    table = JoinByTime(table, ReadTopic(bag, path, second), join, path);
  }
  return table;
}

namespace {

CsvTable ReadTopic(const Bag& bag, const std::string& path, const BagOptions& options) {
  const std::string where = options.where.empty() ? path : options.where;
  if (options.topic.empty() || options.fields.empty()) {
    std::set<std::string> all;
    for (const auto& [id, c] : bag.connections) all.insert(c.topic + " (" + c.type + ")");
    throw std::invalid_argument(where + ": read." + (options.topic.empty() ? "topic" : "fields") + ": missing, expected " +
                                (options.topic.empty() ? "the topic to read from " + path + ": " + Join({all.begin(), all.end()})
                                                       : "a mapping column: field path"));
  }
  std::set<std::uint32_t> conns;
  std::string type, definition;
  std::set<std::string> topics;
  for (const auto& [id, c] : bag.connections) {
    topics.insert(c.topic + " (" + c.type + ")");
    if (c.topic != options.topic) continue;
    if (!type.empty() && c.type != type) {
      Fail(path, "topic " + options.topic + " carries two message types (" + type + ", " + c.type + ")");
    }
    conns.insert(id);
    type = c.type;
    definition = c.definition;
  }
  if (conns.empty()) {
    throw std::invalid_argument(where + ": read.topic: found '" + options.topic + "', expected a topic of " + path +
                                ": " + (topics.empty() ? "(none)" : Join({topics.begin(), topics.end()})));
  }
  const MsgTypes types = ParseDefinitions(path, type, definition);
  std::vector<std::string> leaves;
  std::size_t leaf_visits = 0;
  Leaves(types, type, "", &leaves, &leaf_visits);

  // Check the paths against the definition before decoding: a wrong one lists what exists.
  for (std::size_t c = 0; c < options.fields.size(); ++c) {
    const auto& [name, field] = options.fields[c];
    if (field == "@time") continue;
    std::string t = type;
    bool ok = true;
    std::string generic;  // the path with [] for indices
    std::istringstream parts(field);
    std::string part;
    while (ok && std::getline(parts, part, '.')) {
      const std::size_t b = part.find('[');
      const std::string fname = part.substr(0, b);
      const auto it = types.find(t);
      const MsgField* f = nullptr;
      if (it != types.end()) {
        for (const MsgField& x : it->second) f = x.name == fname ? &x : f;
      }
      if (!f || (b == std::string::npos) != (f->array < 0) ||
          (b != std::string::npos && (part.back() != ']' || part.find_first_not_of("0123456789", b + 1) != part.size() - 1))) {
        ok = false;
        break;
      }
      generic += (generic.empty() ? "" : ".") + fname + (b == std::string::npos ? "" : "[]");
      t = f->type;
    }
    if (ok && (!IsPrimitive(t) || t == "string")) ok = false;
    if (!ok) {
      const std::string at = c < options.field_where.size() ? options.field_where[c] : where;
      throw std::invalid_argument(at + ": read.fields." + name + ": found '" + field + "', expected a numeric field of " +
                                  type + " (topic " + options.topic + "): " + Join(leaves) + ", or @time");
    }
  }

  CsvTable table;
  table.path = path;
  for (const auto& [name, field] : options.fields) table.names.push_back(name);
  table.columns.assign(options.fields.size(), {});
  std::size_t number = 0;
  std::map<std::string, double> values;
  std::map<std::string, std::size_t> min_bytes;
  std::size_t visits = 0;
  const std::size_t max_visits = std::size_t{1000000} + 16 * bag.bytes.size();
  for (const Record& r : bag.messages) {
    if (!conns.count(FieldU32(path, r, "conn"))) continue;
    ++number;
    values.clear();
    Decoder d{path, types, r.data, 0, number, &values, &min_bytes, &visits, max_visits};
    d.Message(type, "");
    const auto time = r.header.find("time");
    for (std::size_t c = 0; c < options.fields.size(); ++c) {
      const std::string& field = options.fields[c].second;
      double v = 0.0;
      if (field == "@time") {
        if (time == r.header.end() || time->second.size() != 8) Fail(path, "message " + std::to_string(number) + ": no time");
        const auto* p = reinterpret_cast<const unsigned char*>(time->second.data());
        v = static_cast<double>(U32(p)) + static_cast<double>(U32(p + 4)) * 1e-9;
      } else {
        const auto it = values.find(field);
        if (it == values.end()) {
          Fail(path, "message " + std::to_string(number) + " of " + options.topic + ": " + field +
                         ": index out of range (read.fields." + options.fields[c].first + ")");
        }
        v = it->second;
      }
      if (!std::isfinite(v)) {
        Fail(path, "message " + std::to_string(number) + " of " + options.topic + ": " + field + " = " +
                       std::to_string(v) + ", expected a finite number");
      }
      table.columns[c].push_back(v);
    }
    table.AddRow(number);
  }
  if (number == 0) Fail(path, "topic " + options.topic + " has no messages");
  return table;
}

}  // namespace

}  // namespace omnitune::ident
