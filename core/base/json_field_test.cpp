#include "core/base/json_field.h"

#include <gtest/gtest.h>

#include "core/base/error.h"

namespace lumiere {
namespace {

TEST(JsonField, SyntaxErrorsGiveLineAndColumn) {
  try {
    ParseJson("{\n  \"a\": 1,\n  \"b\": ]\n}", "x.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "x.json");
    EXPECT_EQ(e.where(), AtLineColumn(3, 8));
    EXPECT_NE(std::string(e.what()).find("JSON syntax error"), std::string::npos);
  }
}

TEST(JsonField, TruncatedDocumentsAreSyntaxErrors) {
  EXPECT_THROW(ParseJson("{\"a\": [1, 2", "x.json"), InputError);
  EXPECT_THROW(ParseJson("", "x.json"), InputError);
}

// Found by the JSON fuzzer: nlohmann throws out_of_range, not parse_error,
// for a number too large for a double; it must be an InputError, not abort().
TEST(JsonField, NumbersTooLargeForADoubleAreInputErrors) {
  try {
    ParseJson("{\"walls\": [1, 7777777777e777777777777777777777777777]}", "groups.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "groups.json");
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
    EXPECT_EQ(e.where(), "line 1, column 15");  // where the number starts
  }
}

// Messages are one printable line per part: control characters escaped, a
// huge part cut with its length.
TEST(Errors, MessagesArePrintableAndBounded) {
  const InputError nul(std::string("a\0b.json", 8), "", std::string("bad \x01") + std::string(5000, 'x'));
  const std::string what = nul.what();
  EXPECT_EQ(what.rfind("a\\x00b.json: bad \\x01", 0), 0u) << what.substr(0, 40);
  EXPECT_NE(what.find("... (5005 bytes in all)"), std::string::npos);
  EXPECT_LT(what.size(), 2100u);
  EXPECT_THROW(CheckOptions("--x", [] { throw std::invalid_argument("out of range"); }), InputError);
  EXPECT_NO_THROW(CheckOptions("--x", [] {}));
}

TEST(JsonField, WrongTypesNameTheFieldPath) {
  const auto doc = ParseJson(R"({"tags": [{"id": 0}, {"id": "seven"}]})", "tags.json");
  const JsonField top(doc, "tags.json");
  EXPECT_EQ(top["tags"][0]["id"].Integer(), 0);
  try {
    top["tags"][1]["id"].Integer();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), AtField("tags[1].id"));
    EXPECT_NE(std::string(e.what()).find("expected an integer, got a string"), std::string::npos) << e.what();
  }
}

TEST(JsonField, MissingAndOptionalFields) {
  const auto doc = ParseJson(R"({"a": null, "b": 2.5})", "f.json");
  const JsonField top(doc, "f.json");
  EXPECT_FALSE(top.Optional("a"));
  EXPECT_FALSE(top.Optional("c"));
  EXPECT_DOUBLE_EQ(top.Optional("b")->Number(), 2.5);
  try {
    top["c"];
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), AtField("c"));
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos);
  }
}

TEST(JsonField, NumbersAreChecked) {
  const auto doc = ParseJson(R"({"n": -1, "big": 1e12, "f": 2.5, "arr": [1, 2]})", "f.json");
  const JsonField top(doc, "f.json");
  EXPECT_THROW(top["n"].PositiveNumber(), InputError);
  EXPECT_THROW(top["n"].NonNegativeInteger(), InputError);
  EXPECT_THROW(top["big"].Integer(), InputError);
  EXPECT_THROW(top["f"].Integer(), InputError);
  EXPECT_THROW(top["arr"].Numbers<3>(), InputError);
  EXPECT_THROW(top["arr"][2], InputError);
  EXPECT_EQ((top["arr"].Numbers<2>()), (std::array<double, 2>{1, 2}));
}

}  // namespace
}  // namespace lumiere
