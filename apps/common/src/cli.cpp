#include "apace/app/cli.hpp"

#include <charconv>
#include <iostream>
#include <sstream>

#ifndef APACE_VERSION
#define APACE_VERSION "0.0.0"
#endif

namespace apace {

const char* apace_version() { return "apace " APACE_VERSION; }

std::optional<CliArgs> parse_cli(int argc, char** argv, const CliSpec& spec, int* exit_code) {
  CliArgs args;
  *exit_code = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << spec.usage;
      return std::nullopt;
    }
    if (a == "--version") {
      std::cout << spec.program << " (" << apace_version() << ")\n";
      return std::nullopt;
    }
    if (a.rfind("--", 0) == 0) {
      std::string key = a, val;
      const auto eq = a.find('=');
      const bool inline_value = eq != std::string::npos;
      if (inline_value) {
        key = a.substr(0, eq);
        val = a.substr(eq + 1);
      }
      if (spec.flags.count(key) && !inline_value) {
        args.flags.insert(key);
        continue;
      }
      if (!spec.with_value.count(key)) {
        std::cerr << spec.program << ": unknown option '" << key << "' (see --help)\n";
        *exit_code = 2;
        return std::nullopt;
      }
      if (!inline_value) {
        if (i + 1 >= argc) {
          std::cerr << spec.program << ": option '" << key << "' needs a value\n";
          *exit_code = 2;
          return std::nullopt;
        }
        val = argv[++i];
      }
      args.values[key] = val;
      continue;
    }
    args.positional.push_back(a);
  }
  return args;
}

std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

bool parse_count(const std::string& text, long long lo, long long hi, long long* out) {
  long long v = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || res.ec != std::errc() || res.ptr != text.data() + text.size() || v < lo || v > hi) return false;
  *out = v;
  return true;
}

bool parse_count(const std::string& text, int lo, int hi, int* out) {
  long long v = 0;
  if (!parse_count(text, static_cast<long long>(lo), static_cast<long long>(hi), &v)) return false;
  *out = static_cast<int>(v);
  return true;
}

}  // namespace apace
