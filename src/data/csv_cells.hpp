#pragma once
// The cells of one comma-separated line (private to data/): a trailing comma gives a last, empty cell.

#include <sstream>
#include <string>
#include <vector>

namespace iaplan::data {

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    out.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') {
    out.emplace_back();
  }
  return out;
}

}  // namespace iaplan::data
