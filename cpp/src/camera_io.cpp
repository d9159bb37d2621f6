// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
// A calibration on disk: written as JSON (save_calibration), read from that JSON or from a plain
// `H.txt` (load_calibration), with a small JSON reader of its own.
#include "emonav/camera.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <utility>

#include "emonav/error.hpp"

namespace emonav {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- a small JSON reader (objects, arrays, numbers, strings, true/false/null) ------------------

struct Json {
  enum class Type { null, boolean, number, string, array, object } type = Type::null;
  double number = 0;
  std::string text;
  std::vector<Json> items;                            // array
  std::vector<std::pair<std::string, Json>> members;  // object
  const Json* find(const std::string& key) const {
    for (const auto& m : members)
      if (m.first == key) return &m.second;
    return nullptr;
  }
};

class JsonReader {
 public:
  JsonReader(const std::string& s, const std::string& file) : s_(s), file_(file) {}

  Json document() {
    Json v = value(0);
    skip_space();
    if (pos_ != s_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i < pos_ && i < s_.size(); ++i) {
      if (s_[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    EMONAV_CHECK(false, file_ << ":" << line << ":" << col << ": malformed JSON: " << what);
    std::abort();  // unreachable
  }
  void skip_space() {
    while (pos_ < s_.size() && std::strchr(" \t\r\n", s_[pos_]) != nullptr) ++pos_;
  }
  bool eat(char c) {
    skip_space();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) fail(std::string("expected '") + c + "'");
  }
  bool word(const char* w) {
    const std::size_t n = std::strlen(w);
    if (s_.compare(pos_, n, w) != 0) return false;
    pos_ += n;
    return true;
  }
  std::string string_literal() {
    expect('"');
    std::string out;
    while (pos_ < s_.size() && s_[pos_] != '"') {
      char c = s_[pos_++];
      if (c == '\\') {
        if (pos_ >= s_.size()) break;
        c = s_[pos_++];
        if (c == 'u') {  // keys and values here are ASCII: keep the escape as written
          out += "\\u";
          continue;
        }
        const char* from = "\"\\/bfnrt";
        const char* to = "\"\\/\b\f\n\r\t";
        const char* at = std::strchr(from, c);
        if (at == nullptr) fail(std::string("bad escape \\") + c);
        c = to[at - from];
      }
      out += c;
    }
    if (pos_ >= s_.size()) fail("unterminated string");
    ++pos_;
    return out;
  }
  Json value(int depth) {
    if (depth > 64) fail("nested too deeply");
    skip_space();
    if (pos_ >= s_.size()) fail("unexpected end of file");
    Json v;
    const char c = s_[pos_];
    if (c == '{') {
      ++pos_;
      v.type = Json::Type::object;
      if (eat('}')) return v;
      do {
        skip_space();
        std::string key = string_literal();
        expect(':');
        v.members.emplace_back(std::move(key), value(depth + 1));
      } while (eat(','));
      expect('}');
    } else if (c == '[') {
      ++pos_;
      v.type = Json::Type::array;
      if (eat(']')) return v;
      do v.items.push_back(value(depth + 1));
      while (eat(','));
      expect(']');
    } else if (c == '"') {
      v.type = Json::Type::string;
      v.text = string_literal();
    } else if (word("true")) {
      v.type = Json::Type::boolean;
      v.number = 1;
    } else if (word("false")) {
      v.type = Json::Type::boolean;
    } else if (word("null")) {
      v.type = Json::Type::null;
    } else {
      const char* begin = s_.c_str() + pos_;
      char* end = nullptr;
      errno = 0;
      v.number = std::strtod(begin, &end);
      if (end == begin || (c != '-' && (c < '0' || c > '9'))) fail("expected a value");
      pos_ += static_cast<std::size_t>(end - begin);
      v.type = Json::Type::number;
    }
    return v;
  }

  const std::string& s_;
  const std::string& file_;
  std::size_t pos_ = 0;
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EMONAV_CHECK(in.good(),
               path << ": cannot open calibration file (" << std::strerror(errno) << ")");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

CalibrationResult from_matrix(const std::array<double, 9>& h, const std::string& path) {
  CalibrationResult r;
  try {
    r.homography = Homography(h);
  } catch (const invalid_argument& e) {
    EMONAV_CHECK(false, path << ": " << e.what());
  }
  r.rms_error_m = r.median_error_m = r.max_error_m = r.rms_error_px = kNaN;
  return r;
}

CalibrationResult parse_json(const std::string& text, const std::string& path) {
  const Json doc = JsonReader(text, path).document();
  EMONAV_CHECK(doc.type == Json::Type::object, path << ": the JSON is not an object");
  const Json* m = doc.find("image_to_ground");
  EMONAV_CHECK(m != nullptr, path << ": no \"image_to_ground\" key (a 3 x 3 array)");
  std::array<double, 9> h{};
  bool ok = m->type == Json::Type::array && m->items.size() == 3;
  for (std::size_t r = 0; ok && r < 3; ++r) {
    const Json& row = m->items[r];
    ok = row.type == Json::Type::array && row.items.size() == 3;
    for (std::size_t c = 0; ok && c < 3; ++c) {
      ok = row.items[c].type == Json::Type::number;
      h[3 * r + c] = row.items[c].number;
    }
  }
  EMONAV_CHECK(ok, path << ": \"image_to_ground\" must be 3 rows of 3 numbers");
  CalibrationResult out = from_matrix(h, path);
  const auto number = [&](const char* key, double& field) {
    const Json* v = doc.find(key);
    if (v == nullptr || v->type == Json::Type::null) return;
    EMONAV_CHECK(v->type == Json::Type::number, path << ": \"" << key << "\" must be a number");
    field = v->number;
  };
  const auto count = [&](const char* key, int& field) {
    double d = 0;
    number(key, d);
    EMONAV_CHECK(d >= 0 && d <= 1e9 && d == std::floor(d),
                 path << ": \"" << key << "\" must be a count >= 0, got " << d);
    field = static_cast<int>(d);
  };
  number("rms_error_m", out.rms_error_m);
  number("median_error_m", out.median_error_m);
  number("max_error_m", out.max_error_m);
  number("rms_error_px", out.rms_error_px);
  count("points", out.points);
  count("inliers", out.inliers);
  return out;
}

CalibrationResult parse_plain(const std::string& text, const std::string& path, PixelOrder order) {
  std::istringstream in(text);
  std::array<double, 9> h{};
  std::string token;
  std::size_t n = 0;
  while (in >> token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    EMONAV_CHECK(end != token.c_str() && *end == '\0',
                 path << ": not a number: '" << token << "' (an H.txt holds 9 numbers)");
    EMONAV_CHECK(n < 9, path << ": more than 9 numbers (an H.txt is one 3 x 3 matrix)");
    h[n++] = v;
  }
  EMONAV_CHECK(n == 9, path << ": " << n << " numbers, expected 9 (a 3 x 3 matrix)");
  if (order == PixelOrder::row_col)  // H_uv = H_rc · S, S swapping the first two coordinates
    for (int r = 0; r < 3; ++r) std::swap(h[3 * r], h[3 * r + 1]);
  return from_matrix(h, path);
}

void write_number(std::ostream& os, double v) {
  if (std::isfinite(v))
    os << v;
  else
    os << "null";
}

}  // namespace

void save_calibration(const std::string& json_path, const CalibrationResult& result) {
  std::ostringstream os;
  os << std::setprecision(17);
  const auto& h = result.homography.matrix();
  os << "{\n  \"format\": \"emonav-calibration-1\",\n  \"image_to_ground\": [\n";
  for (int r = 0; r < 3; ++r)
    os << "    [" << h[3 * r] << ", " << h[3 * r + 1] << ", " << h[3 * r + 2] << "]"
       << (r < 2 ? ",\n" : "\n");
  os << "  ],\n";
  const std::pair<const char*, double> errors[] = {{"rms_error_m", result.rms_error_m},
                                                   {"median_error_m", result.median_error_m},
                                                   {"max_error_m", result.max_error_m},
                                                   {"rms_error_px", result.rms_error_px}};
  for (const auto& e : errors) {
    os << "  \"" << e.first << "\": ";
    write_number(os, e.second);
    os << ",\n";
  }
  os << "  \"points\": " << result.points << ",\n  \"inliers\": " << result.inliers << "\n}\n";

  const std::string tmp = json_path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    EMONAV_CHECK(out.good(),
                 json_path << ": cannot write calibration (" << std::strerror(errno) << ")");
    out << os.str();
    out.flush();
    if (!out.good()) {
      std::remove(tmp.c_str());
      EMONAV_CHECK(false, json_path << ": writing the calibration failed");
    }
  }
  if (std::rename(tmp.c_str(), json_path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    EMONAV_CHECK(false, json_path << ": cannot move the calibration into place ("
                                  << std::strerror(e) << ")");
  }
}

CalibrationResult load_calibration(const std::string& path, PixelOrder order) {
  const std::string text = read_text(path);
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  EMONAV_CHECK(first != std::string::npos, path << ": empty calibration file");
  if (text[first] == '{') {
    EMONAV_CHECK(order == PixelOrder::uv,
                 path << ": a JSON calibration is always (u, v); row_col applies to H.txt only");
    return parse_json(text, path);
  }
  return parse_plain(text, path, order);
}

}  // namespace emonav
