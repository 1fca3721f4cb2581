#pragma once
// Command-line parsing shared by the tools: --key value and --flag options, with
// errors for unknown options and missing values. Every tool has --help and --version.
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace apace {

struct CliSpec {
  std::string program;
  std::string usage;                  // printed by --help
  std::set<std::string> with_value;   // options that take a value, e.g. "--scenario"
  std::set<std::string> flags;        // options without a value
};

struct CliArgs {
  std::map<std::string, std::string> values;
  std::set<std::string> flags;
  std::vector<std::string> positional;
  std::optional<std::string> get(const std::string& k) const {
    auto it = values.find(k);
    return it == values.end() ? std::nullopt : std::optional<std::string>(it->second);
  }
  bool has(const std::string& f) const { return flags.count(f) != 0; }
};

// Returns the parsed args, or nullopt after printing help/version (exit_code 0) or an error
// (exit_code 2) to the right stream.
std::optional<CliArgs> parse_cli(int argc, char** argv, const CliSpec& spec, int* exit_code);

// "a,b,,c" -> {"a", "b", "c"} (empty items dropped).
std::vector<std::string> split_list(const std::string& list);
// A whole decimal number in [lo, hi]; false for anything else.
bool parse_count(const std::string& text, long long lo, long long hi, long long* out);
bool parse_count(const std::string& text, int lo, int hi, int* out);

// The project version string, e.g. "apace 0.1.0".
const char* apace_version();

}  // namespace apace
