// Reading JSON input with errors a user can act on: every accessor knows the
// file and the field path ("tags[2].corners[1]") it reads, and a wrong or
// missing value becomes an InputError naming both and what was expected.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace lumiere {

// Parses `text` (the contents of `file`). A syntax error becomes an InputError
// at "line L, column C".
nlohmann::json ParseJson(std::string_view text, const std::string& file);
// Reads and parses a file; a missing or unreadable file is an InputError.
nlohmann::json ReadJsonFile(const std::string& path, const std::string& shown_name);

class JsonField {
 public:
  JsonField(const nlohmann::json& value, std::string file, std::string path = "")
      : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

  const nlohmann::json& value() const { return *value_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

  // A required member of an object.
  JsonField operator[](const std::string& key) const;
  // An optional member: nullopt when absent (or null, when `null_is_absent`).
  std::optional<JsonField> Optional(const std::string& key, bool null_is_absent = true) const;
  // An element of an array.
  JsonField operator[](size_t index) const;

  bool IsNull() const { return value_->is_null(); }
  void ExpectObject() const;
  size_t ArraySize() const;  // expects an array

  double Number() const;  // any finite JSON number
  double PositiveNumber() const;
  int Integer() const;  // a JSON integer that fits an int
  int NonNegativeInteger() const;
  bool Boolean() const;
  std::string String() const;
  template <size_t N>
  std::array<double, N> Numbers() const {
    if (ArraySize() != N) Fail("an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) out[i] = (*this)[i].Number();
    return out;
  }

  // Throws an InputError at this field: "expected WHAT, got KIND".
  [[noreturn]] void Fail(const std::string& expected) const;
  // Throws an InputError at this field with a free-form message.
  [[noreturn]] void Error(const std::string& message) const;

 private:
  std::string Child(const std::string& key) const;
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
};

// JSON text for output: names from the user's files may hold bytes that are
// not UTF-8, which are replaced (U+FFFD) rather than failing the write.
std::string ToJsonText(const nlohmann::json& value, int indent = 1);

// "a number", "a string", ... for messages.
std::string JsonKind(const nlohmann::json& value);

}  // namespace lumiere
