// libFuzzer target: the case-file parser and validator (io::parse_case) on arbitrary bytes.
// Any input must either give a valid Case or be refused with a CaseError; anything else
// (another exception, a crash, a sanitizer report, a hang) is a bug.
//
// The first line of the input, when it starts with "#set ", is taken as a list of
// space-separated --set overrides, so the override path is fuzzed too.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "centridem/io/case.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  if (text.rfind("#set ", 0) == 0) {
    const std::size_t eol = text.find('\n');
    std::istringstream line(text.substr(5, eol == std::string::npos ? std::string::npos : eol - 5));
    for (std::string item; line >> item;) overrides.push_back(item);
  }
  try {
    const centridem::io::Case c = centridem::io::parse_case(text, "fuzz-input", overrides);
    // A case that passed validation must describe a runnable system.
    if (!(c.material.diameter > 0) || !(c.domain.flowing_particles > 0)) __builtin_trap();
  } catch (const centridem::io::CaseError&) {
  }
  return 0;
}
