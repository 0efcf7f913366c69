// A numeric table with named columns: one row per iteration, written as CSV with a header line.
// Numbers are printed in the shortest form that reads back to the same double, so two runs with
// identical results give byte-identical files.
#pragma once

#include <string>
#include <vector>

namespace nbv {

class Table {
 public:
  Table() = default;
  explicit Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}

  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return rows_.size(); }
  // Throws std::invalid_argument when the row length differs from the column count.
  void addRow(std::vector<double> row);
  const std::vector<double>& row(std::size_t i) const { return rows_[i]; }
  // Index of a column; throws std::out_of_range naming it when absent.
  std::size_t index(const std::string& column) const;
  std::vector<double> column(const std::string& name) const;

  void writeCsv(const std::string& path) const;  // atomic

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

// Shortest round-trip text of a double ("3", "0.1", "1e-07", "nan").
std::string formatNumber(double v);

double median(std::vector<double> values);
double mean(const std::vector<double>& values);

}  // namespace nbv
