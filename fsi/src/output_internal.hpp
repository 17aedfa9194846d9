// Shared by the output files of fsi/ (vtk.cpp, output_files.cpp).
#pragma once

#include <string>

namespace fsi {

// The shortest text that reads back to the same double ("nan" for NaN): the CSV files and the
// .pvd time steps.
std::string shortest_text(double x);
// A CSV field (RFC 4180): quoted, with its quotes doubled, if it holds a comma, a quote or a line break.
std::string csv_field(const std::string& text);

}  // namespace fsi
