// SPDX-License-Identifier: Apache-2.0
#include "engine/io/text_scanner.h"

#include <gtest/gtest.h>

#include "engine/io/byte_reader.h"
#include "engine/io/parse_error.h"

namespace xmpvo {
namespace {

std::string ErrorOf(auto&& f) {
  try {
    f();
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(TextScanner, TokensNumbersAndLines) {
  TextScanner s("a 12\n\n -3.5e2 1.0D+01\nrest of line\nlast", "f.txt");
  EXPECT_EQ(s.Token("word"), "a");
  EXPECT_EQ(s.Int("count"), 12);
  EXPECT_DOUBLE_EQ(s.Double("x"), -350.0);
  EXPECT_EQ(s.line(), 3);
  EXPECT_DOUBLE_EQ(s.Double("y"), 10.0);  // Fortran exponent
  s.SkipLine();
  EXPECT_EQ(s.RestOfLine(), "rest of line");
  EXPECT_EQ(s.PeekToken(), "last");
  EXPECT_EQ(s.Token("w"), "last");
  EXPECT_TRUE(s.AtEnd());
}

TEST(TextScanner, ErrorsNameFileAndLine) {
  TextScanner s("1\n2\nxyz\n", "mesh.node");
  s.Int("a");
  s.Int("b");
  EXPECT_EQ(ErrorOf([&] { s.Int("vertex index"); }),
            "mesh.node:3: expected vertex index (an integer), found 'xyz'");
  TextScanner t("1 nan", "m.vtk");
  t.Int("n");
  EXPECT_NE(
      ErrorOf([&] { t.FiniteDouble("x coordinate"); }).find("m.vtk:1: x coordinate is not finite"),
      std::string::npos);
  TextScanner u("", "empty.msh");
  EXPECT_NE(ErrorOf([&] { u.Token("header"); }).find("end of file"), std::string::npos);
  TextScanner v("-4", "v");
  EXPECT_NE(ErrorOf([&] { v.Unsigned("count"); }).find("non-negative"), std::string::npos);
}

TEST(TextScanner, RejectsPartialNumbers) {
  int64_t i;
  double d;
  EXPECT_FALSE(ParseInt("12x", i));
  EXPECT_FALSE(ParseInt("", i));
  EXPECT_TRUE(ParseInt("+7", i));
  EXPECT_EQ(i, 7);
  EXPECT_FALSE(ParseDouble("1.5.2", d));
  EXPECT_TRUE(ParseDouble("1e-400", d));  // underflow is not an error
  EXPECT_TRUE(EqualsNoCase("POINTS", "points"));
}

TEST(ByteReader, BoundsAndEndianness) {
  const std::string bytes("\x00\x00\x00\x2a\x2a\x00", 6);
  ByteReader r(bytes, "b.vtk", 100);
  EXPECT_EQ(r.Read<int32_t>(true, "count"), 42);
  EXPECT_EQ(r.Read<int16_t>(false, "short"), 42);
  EXPECT_EQ(ErrorOf([&] { r.Read<int32_t>(true, "cell id"); }),
            "b.vtk: byte 106: truncated: cell id needs 4 bytes, 0 left");
}

}  // namespace
}  // namespace xmpvo
