#pragma once
// JSON inside the workflow: the documents are built and read as nlohmann::json here and leave
// the module as text.

#include <nlohmann/json.hpp>

#include <string>

#include "omnitune/common/input_check.h"

namespace omnitune::workflow {

/// The text of a document as every output holds it (indent 2, invalid UTF-8 replaced).
[[nodiscard]] inline std::string DocumentText(const nlohmann::json& doc) { return common::DumpJson(doc); }

/// Prints `doc` as JSON on stdout (for --json).
void PrintJson(const nlohmann::json& doc);

/// Reads a whole JSON document, with the file and position in any parse error.
[[nodiscard]] nlohmann::json ReadJsonFile(const std::string& path);

/// A document held as text, read back (the report's tables of the score and sweep documents).
[[nodiscard]] inline nlohmann::json ParseDocument(const std::string& text) { return nlohmann::json::parse(text); }

}  // namespace omnitune::workflow
