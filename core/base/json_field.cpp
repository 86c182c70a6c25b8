#include "core/base/json_field.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/base/error.h"
#include "core/base/text_file.h"

namespace lumiere {

namespace {

// "line L, column C" of byte `offset` of `text`.
std::string LineColumnAt(std::string_view text, size_t offset) {
  int line = 1, column = 1;
  for (size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return AtLineColumn(line, column);
}

}  // namespace

nlohmann::json ParseJson(std::string_view text, const std::string& file) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based offset of the offending byte (past the end for a
    // truncated document).
    const size_t offset = e.byte == 0 ? 0 : std::min<size_t>(e.byte - 1, text.size());
    // nlohmann's message starts "[json.exception.parse_error.101] parse error at line..";
    // keep only the part after the last ": ".
    std::string message = e.what();
    if (auto colon = message.rfind(": "); colon != std::string::npos) message = message.substr(colon + 2);
    throw InputError(file, LineColumnAt(text, offset), "JSON syntax error: " + message);
  } catch (const nlohmann::json::exception& e) {
    // Not a syntax error but a value the parser cannot hold (error 406: a
    // number too large for a double, found by fuzzing).
    std::string message = e.what();
    if (auto bracket = message.find("] "); bracket != std::string::npos)
      message = message.substr(bracket + 2);
    // The parser gives no position, but names the number ("... parsing '1e999'"):
    // its first occurrence in the text is where it is.
    std::string where;
    const size_t open = message.find('\''), close = message.rfind('\'');
    if (open != std::string::npos && close > open + 1)
      if (const size_t at = text.find(message.substr(open + 1, close - open - 1));
          at != std::string_view::npos)
        where = LineColumnAt(text, at);
    throw InputError(file, where, "JSON value out of range: " + message);
  }
}

nlohmann::json ReadJsonFile(const std::string& path, const std::string& shown_name) {
  return ParseJson(ReadTextFile(path, shown_name), shown_name);
}

std::string ToJsonText(const nlohmann::json& value, int indent) {
  return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string JsonKind(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
      return "null";
    case nlohmann::json::value_t::object:
      return "an object";
    case nlohmann::json::value_t::array:
      return "an array of " + std::to_string(value.size());
    case nlohmann::json::value_t::string:
      return "a string";
    case nlohmann::json::value_t::boolean:
      return "a boolean";
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
      return "an integer (" + value.dump() + ")";
    case nlohmann::json::value_t::number_float:
      return "a number (" + value.dump() + ")";
    default:
      return "an unknown value";
  }
}

std::string JsonField::Child(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

void JsonField::Fail(const std::string& expected) const {
  throw InputError(file_, AtField(path_.empty() ? "(top level)" : path_),
                   "expected " + expected + ", got " + JsonKind(*value_));
}

void JsonField::Error(const std::string& message) const {
  throw InputError(file_, AtField(path_.empty() ? "(top level)" : path_), message);
}

void JsonField::ExpectObject() const {
  if (!value_->is_object()) Fail("an object");
}

JsonField JsonField::operator[](const std::string& key) const {
  ExpectObject();
  auto it = value_->find(key);
  if (it == value_->end()) throw InputError(file_, AtField(Child(key)), "missing (a required field)");
  return JsonField(*it, file_, Child(key));
}

std::optional<JsonField> JsonField::Optional(const std::string& key, bool null_is_absent) const {
  ExpectObject();
  auto it = value_->find(key);
  if (it == value_->end() || (null_is_absent && it->is_null())) return std::nullopt;
  return JsonField(*it, file_, Child(key));
}

JsonField JsonField::operator[](size_t index) const {
  const size_t n = ArraySize();
  if (index >= n) Fail("at least " + std::to_string(index + 1) + " elements");
  return JsonField((*value_)[index], file_, path_ + "[" + std::to_string(index) + "]");
}

size_t JsonField::ArraySize() const {
  if (!value_->is_array()) Fail("an array");
  return value_->size();
}

double JsonField::Number() const {
  if (!value_->is_number()) Fail("a number");
  const double v = value_->get<double>();
  if (!std::isfinite(v)) Fail("a finite number");
  return v;
}

double JsonField::PositiveNumber() const {
  const double v = Number();
  if (!(v > 0)) Fail("a positive number");
  return v;
}

int JsonField::Integer() const {
  if (value_->is_number_float()) {
    const double v = value_->get<double>();
    if (v == std::floor(v) && std::abs(v) < std::numeric_limits<int>::max()) return int(v);
  }
  if (value_->is_number_unsigned()) {
    if (value_->get<uint64_t>() > uint64_t(std::numeric_limits<int>::max()))
      Fail("an integer that fits 32 bits");
    return int(value_->get<uint64_t>());
  }
  if (!value_->is_number_integer()) Fail("an integer");
  const int64_t v = value_->get<int64_t>();
  if (v > std::numeric_limits<int>::max() || v < std::numeric_limits<int>::min())
    Fail("an integer that fits 32 bits");
  return int(v);
}

int JsonField::NonNegativeInteger() const {
  const int v = Integer();
  if (v < 0) Fail("a non-negative integer");
  return v;
}

bool JsonField::Boolean() const {
  if (!value_->is_boolean()) Fail("true or false");
  return value_->get<bool>();
}

std::string JsonField::String() const {
  if (!value_->is_string()) Fail("a string");
  return value_->get<std::string>();
}

}  // namespace lumiere
