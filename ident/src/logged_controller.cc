#include "omnitune/ident/logged_controller.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "omnitune/common/input_check.h"

namespace omnitune::ident {

namespace {

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    out.push_back(cell);
  }
  while (!out.empty() && out.back().empty()) out.pop_back();
  return out;
}

double Number(const std::string& path, int line, const std::string& key, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
    throw std::invalid_argument(path + ":" + std::to_string(line) + ": " + key + " found '" + common::Excerpt(text, 40) +
                                "', expected a number");
  }
  return v;
}

}  // namespace

std::optional<LoggedController> ReadLoggedController(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open");
  LoggedController c;
  std::string line;
  int n = 0;
  bool rate = false, future = false;
  std::array<bool, 4> axes{};
  while (std::getline(in, line) && n < 40) {
    ++n;
    const std::vector<std::string> cells = Cells(line);
    if (n == 1 && (cells.empty() || cells[0] != "Tctrl:")) return std::nullopt;
    if (cells.empty()) continue;
    const std::string& key = cells[0];
    if (key.rfind("time", 0) == 0) break;  // the table's header: the header block is over
    if (key == "Tctrl:") {
      if (cells.size() < 2) throw std::invalid_argument(path + ":" + std::to_string(n) + ": Tctrl: missing its value");
      c.pose_rate = Number(path, n, key, cells[1]);
      if (!(c.pose_rate > 0.0)) {
        throw std::invalid_argument(path + ":" + std::to_string(n) + ": Tctrl: found " + cells[1] +
                                    ", expected a pose-loop rate > 0 [Hz]");
      }
      rate = true;
      continue;
    }
    const char* names[] = {"kp:", "tau:", "kc:", "td:"};
    std::array<double, 3>* targets[] = {&c.K, &c.tau, &c.Kc, &c.Td};
    bool matched = false;
    for (std::size_t k = 0; k < 4; ++k) {
      if (key != names[k]) continue;
      matched = true;
      if (cells.size() < 4) {
        throw std::invalid_argument(path + ":" + std::to_string(n) + ": " + key + " found " +
                                    std::to_string(cells.size() - 1) + " values, expected three (v, vn, w)");
      }
      for (std::size_t a = 0; a < 3; ++a) (*targets[k])[a] = Number(path, n, key, cells[a + 1]);
      axes[k] = true;
    }
    if (matched) continue;
    if (key == "Filename:" && cells.size() >= 2 && cells[1] == "Nfuture:") {
      std::string next;
      if (!std::getline(in, next)) break;
      ++n;
      const std::vector<std::string> v = Cells(next);
      if (v.size() < 2) {
        throw std::invalid_argument(path + ":" + std::to_string(n) + ": Nfuture: missing (expected 'file,M')");
      }
      c.reference_file = v[0];
      const double m = Number(path, n, "Nfuture:", v[1]);
      if (m < 1.0 || m != std::floor(m) || m > 1000.0) {
        throw std::invalid_argument(path + ":" + std::to_string(n) + ": Nfuture: found " + v[1] +
                                    ", expected a whole number of points >= 1");
      }
      c.future_points = static_cast<int>(m);
      future = true;
    }
  }
  std::string missing;
  if (!rate) missing += " Tctrl:";
  const char* names[] = {"kp:", "tau:", "kc:", "td:"};
  for (std::size_t k = 0; k < 4; ++k) {
    if (!axes[k]) missing += std::string(" ") + names[k];
  }
  if (!future) missing += " Nfuture:";
  if (!missing.empty()) {
    throw std::invalid_argument(path + ": the logger's header lacks" + missing +
                                " (expected Tctrl, kp, tau, kc, td and Filename/Nfuture before the table)");
  }
  return c;
}

}  // namespace omnitune::ident
