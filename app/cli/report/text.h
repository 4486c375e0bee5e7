// Text helpers of `mrta report`: printf into a string, Markdown tables, the shell.
#pragma once

#include <string>
#include <vector>

namespace mrta::cli::report {

/// printf into a std::string.
std::string Fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));

/// A number for gnuplot's data files: %.6g, or "NaN" (the script's missing value).
std::string Number(double v);

/// A Markdown table. `align` has a letter per column, 'l' or 'r'; missing letters mean
/// 'r' (the default: the first column left-aligned, the others right-aligned).
std::string MdTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                    const std::string& align = "l");

/// The first line a shell command prints, "" if it fails or prints nothing.
std::string CommandLine(const std::string& command);

/// The full path of `program` on PATH, "" if absent.
std::string FindOnPath(const std::string& program);

/// This process's command line, shell-quoted where needed (Linux's /proc), else `fallback`.
std::string InvokedCommand(const std::string& fallback);

}  // namespace mrta::cli::report
