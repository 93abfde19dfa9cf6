// devices/REGISTERS.md is the users' copy of the register map in devices/registers.h: every row
// of its holding and input tables must name a register of the code at the same addresses with the
// same type, and every register of the code must have its row, so the document cannot drift.
#include "devices/registers.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <string>

using namespace gonio::devices;

namespace {

struct DocumentedRegister {
  int first = 0, last = 0;
  std::string type;
  int line = 0;
};

// The rows "| 12–13 | rays_per_exposure | u32 | ..." of the table under `heading`, by name.
std::map<std::string, DocumentedRegister> documented(const std::string& heading) {
  std::ifstream in(GONIO_SOURCE_DIR "/devices/REGISTERS.md");
  EXPECT_TRUE(in) << "devices/REGISTERS.md not found";
  const std::regex row(R"(^\| (\d+)(?:–(\d+))? \| ([a-z0-9_]+) \| (u16|u32|f32)(?: bits)? \|)");
  std::map<std::string, DocumentedRegister> rows;
  bool inside = false;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (line.rfind("## ", 0) == 0) inside = line.rfind(heading, 0) == 0;
    std::smatch m;
    if (!inside || !std::regex_search(line, m, row)) continue;
    const int first = std::stoi(m[1]);
    rows[m[3]] = {first, m[2].matched ? std::stoi(m[2]) : first, m[4], number};
  }
  return rows;
}

std::string type_name(RegisterType type) {
  switch (type) {
    case RegisterType::u16: return "u16";
    case RegisterType::u32: return "u32";
    case RegisterType::f32: return "f32";
  }
  return "?";
}

template <class Registers>
void expect_document_matches(const std::string& heading, const Registers& registers) {
  std::map<std::string, DocumentedRegister> rows = documented(heading);
  for (const Register& reg : registers) {
    const auto row = rows.find(std::string(reg.name));
    if (row == rows.end()) {
      ADD_FAILURE() << "REGISTERS.md, " << heading << ": no row for " << describe(reg);
      continue;
    }
    const DocumentedRegister& doc = row->second;
    EXPECT_EQ(doc.first, reg.address) << "REGISTERS.md:" << doc.line << ": " << reg.name;
    EXPECT_EQ(doc.last, reg.address + reg.words() - 1) << "REGISTERS.md:" << doc.line << ": " << reg.name;
    EXPECT_EQ(doc.type, type_name(reg.type)) << "REGISTERS.md:" << doc.line << ": " << reg.name;
    rows.erase(row);
  }
  for (const auto& [name, doc] : rows)
    ADD_FAILURE() << "REGISTERS.md:" << doc.line << ": " << name << " is not a register of devices/registers.h";
}

}  // namespace

TEST(RegistersDocument, HoldingTableMatchesTheCode) { expect_document_matches("## Holding registers", holding::all); }

TEST(RegistersDocument, InputTableMatchesTheCode) { expect_document_matches("## Input registers", input::all); }
