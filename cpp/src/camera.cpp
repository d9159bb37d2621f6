// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#include "emonav/camera.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <utility>

#include "emonav/error.hpp"

namespace emonav {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// [x, y] / w of H · [p, 1]; throws when w vanishes (the point maps to infinity).
Vec2 apply(const std::array<double, 9>& h, const Vec2& p, const char* what) {
  const double x = h[0] * p.x + h[1] * p.y + h[2];
  const double y = h[3] * p.x + h[4] * p.y + h[5];
  const double w = h[6] * p.x + h[7] * p.y + h[8];
  EMONAV_CHECK(std::abs(w) > 1e-12 * std::max({std::abs(x), std::abs(y), 1.0}),
               what << " (" << p.x << ", " << p.y << ") maps to infinity (on the horizon line)");
  return {x / w, y / w};
}

double det3(const std::array<double, 9>& h) {
  return h[0] * (h[4] * h[8] - h[5] * h[7]) - h[1] * (h[3] * h[8] - h[5] * h[6]) +
         h[2] * (h[3] * h[7] - h[4] * h[6]);
}

std::string matrix_text(const std::array<double, 9>& h) {
  std::ostringstream os;
  os << std::setprecision(17) << '[';
  for (int r = 0; r < 3; ++r) {
    os << (r ? ", [" : "[");
    for (int c = 0; c < 3; ++c) os << (c ? ", " : "") << h[3 * r + c];
    os << ']';
  }
  os << ']';
  return os.str();
}

// Smallest over largest eigenvalue of the points' scatter matrix: 0 for collinear (or
// coincident) points, 1 for an isotropic spread.
double spread_ratio(const std::vector<Vec2>& pts) {
  Vec2 mean;
  for (const Vec2& p : pts) mean += p;
  mean = mean / static_cast<double>(pts.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (const Vec2& p : pts) {
    const Vec2 d = p - mean;
    sxx += d.x * d.x;
    sxy += d.x * d.y;
    syy += d.y * d.y;
  }
  const double tr = sxx + syy, disc = std::sqrt((sxx - syy) * (sxx - syy) + 4 * sxy * sxy);
  const double hi = 0.5 * (tr + disc), lo = 0.5 * (tr - disc);
  return hi > 0 ? std::max(lo, 0.0) / hi : 0.0;
}

// Hartley normalisation: x' = s (x − c) with the centroid c and mean distance √2 afterwards.
Eigen::Matrix3d normaliser(const std::vector<Vec2>& pts, const std::vector<unsigned char>& keep) {
  Vec2 c;
  double n = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (keep[i]) {
      c += pts[i];
      ++n;
    }
  c = c / n;
  double spread = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (keep[i]) spread += norm(pts[i] - c);
  const double s = std::sqrt(2.0) * n / spread;
  Eigen::Matrix3d T;
  T << s, 0, -s * c.x, 0, s, -s * c.y, 0, 0, 1;
  return T;
}

// Gauss–Newton on the ground-plane error of the kept pairs, in double precision and normalised
// coordinates, from cv::findHomography's estimate (which fits in float32: ~1e-7 relative).
// Returns h, refined where that lowers the summed squared error.
std::array<double, 9> refine(const std::array<double, 9>& h, const std::vector<Vec2>& px,
                             const std::vector<Vec2>& g, const std::vector<unsigned char>& keep) {
  const Eigen::Matrix3d Ti = normaliser(px, keep), Tg = normaliser(g, keep);
  const Eigen::Matrix3d H0 =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(h.data());
  Eigen::Matrix3d Hn = Tg * H0 * Ti.inverse();
  if (std::abs(Hn(2, 2)) < 1e-8 * Hn.norm()) return h;  // keep h22 = 1 as the gauge
  Hn /= Hn(2, 2);
  std::vector<Eigen::Vector2d> a, b;
  for (std::size_t i = 0; i < px.size(); ++i)
    if (keep[i]) {
      a.push_back((Ti * Eigen::Vector3d(px[i].x, px[i].y, 1)).head<2>());
      b.push_back((Tg * Eigen::Vector3d(g[i].x, g[i].y, 1)).head<2>());
    }
  const auto n = static_cast<Eigen::Index>(a.size());
  const auto residuals = [&](const Eigen::Matrix3d& H, Eigen::VectorXd& r) {
    r.resize(2 * n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d q = H * Eigen::Vector3d(a[i].x(), a[i].y(), 1);
      if (!(std::abs(q.z()) > 1e-12)) return false;
      r.segment<2>(2 * i) = q.head<2>() / q.z() - b[i];
    }
    return true;
  };
  Eigen::VectorXd r, r_new;
  if (!residuals(Hn, r)) return h;
  double cost = r.squaredNorm();
  Eigen::MatrixXd J(2 * n, 8);
  bool improved = false;
  for (int it = 0; it < 10 && cost > 0; ++it) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double u = a[i].x(), v = a[i].y();
      const Eigen::Vector3d q = Hn * Eigen::Vector3d(u, v, 1);
      const double w = q.z(), gx = q.x() / w, gy = q.y() / w;
      J.row(2 * i) << u / w, v / w, 1 / w, 0, 0, 0, -gx * u / w, -gx * v / w;
      J.row(2 * i + 1) << 0, 0, 0, u / w, v / w, 1 / w, -gy * u / w, -gy * v / w;
    }
    const Eigen::VectorXd delta = J.colPivHouseholderQr().solve(-r);
    Eigen::Matrix3d candidate = Hn;
    for (int k = 0; k < 8; ++k) candidate(k / 3, k % 3) += delta[k];
    if (!residuals(candidate, r_new) || !(r_new.squaredNorm() < cost)) break;
    Hn = candidate;
    r = r_new;
    cost = r.squaredNorm();
    improved = true;
  }
  if (!improved) return h;
  Eigen::Matrix3d H = Tg.inverse() * Hn * Ti;
  H /= std::abs(H(2, 2)) > 1e-12 * H.norm() ? H(2, 2) : H.norm();
  std::array<double, 9> out{};
  for (int k = 0; k < 9; ++k) out[k] = H(k / 3, k % 3);
  return out;
}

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

// ---- Homography
// ----------------------------------------------------------------------------------

Homography::Homography() : H_GI_{1, 0, 0, 0, 1, 0, 0, 0, 1}, H_IG_{1, 0, 0, 0, 1, 0, 0, 0, 1} {}

Homography::Homography(const std::array<double, 9>& H_GI) : H_GI_(H_GI) {
  double norm_sq = 0;
  for (double v : H_GI) {
    EMONAV_CHECK(std::isfinite(v), "homography is not finite: " << matrix_text(H_GI));
    norm_sq += v * v;
  }
  const double d = det3(H_GI);
  EMONAV_CHECK(norm_sq > 0 && std::abs(d) > 1e-12 * norm_sq * std::sqrt(norm_sq),
               "homography is singular (det " << d << "): " << matrix_text(H_GI));
  const auto& h = H_GI;
  H_IG_ = {(h[4] * h[8] - h[5] * h[7]) / d, (h[2] * h[7] - h[1] * h[8]) / d,
           (h[1] * h[5] - h[2] * h[4]) / d, (h[5] * h[6] - h[3] * h[8]) / d,
           (h[0] * h[8] - h[2] * h[6]) / d, (h[2] * h[3] - h[0] * h[5]) / d,
           (h[3] * h[7] - h[4] * h[6]) / d, (h[1] * h[6] - h[0] * h[7]) / d,
           (h[0] * h[4] - h[1] * h[3]) / d};
}

Vec2 Homography::to_ground(const Vec2& px) const { return apply(H_GI_, px, "pixel"); }

Vec2 Homography::to_image(const Vec2& p_W) const { return apply(H_IG_, p_W, "ground point"); }

std::array<double, 4> Homography::jacobian(const Vec2& px) const {
  const auto& h = H_GI_;
  const Vec2 g = to_ground(px);
  const double w = h[6] * px.x + h[7] * px.y + h[8];
  // ∂(a/w)/∂u = (h0 − (a/w) h6) / w, and likewise for the other entries.
  return {(h[0] - g.x * h[6]) / w, (h[1] - g.x * h[7]) / w, (h[3] - g.y * h[6]) / w,
          (h[4] - g.y * h[7]) / w};
}

Homography Homography::inverse() const { return Homography(H_IG_); }

// ---- calibration
// ---------------------------------------------------------------------------------

void CalibrationParams::validate() const {
  EMONAV_CHECK(method == CalibrationMethod::least_squares || method == CalibrationMethod::ransac,
               "method must be least_squares or ransac, got " << static_cast<int>(method));
  check_positive(ransac_threshold_m, "ransac_threshold_m");
  EMONAV_CHECK(ransac_iterations >= 1, "ransac_iterations must be >= 1, got " << ransac_iterations);
  EMONAV_CHECK(ransac_confidence > 0 && ransac_confidence < 1,
               "ransac_confidence must be in (0, 1), got " << ransac_confidence);
}

CalibrationResult calibrate(const std::vector<Vec2>& image_px, const std::vector<Vec2>& ground_m,
                            const CalibrationParams& params) {
  params.validate();
  const std::size_t n = image_px.size();
  EMONAV_CHECK(ground_m.size() == n,
               "calibrate: " << n << " image points but " << ground_m.size() << " ground points");
  EMONAV_CHECK(n >= 4, "calibrate: a homography needs at least 4 point pairs, got " << n);
  for (std::size_t i = 0; i < n; ++i) {
    EMONAV_CHECK(is_finite(image_px[i]), "calibrate: image_px[" << i << "] is not finite: ("
                                                                << image_px[i].x << ", "
                                                                << image_px[i].y << ")");
    EMONAV_CHECK(is_finite(ground_m[i]), "calibrate: ground_m[" << i << "] is not finite: ("
                                                                << ground_m[i].x << ", "
                                                                << ground_m[i].y << ")");
  }
  EMONAV_CHECK(spread_ratio(image_px) > 1e-12,
               "calibrate: the image points are degenerate (all on one line, or repeated)");
  EMONAV_CHECK(spread_ratio(ground_m) > 1e-12,
               "calibrate: the ground points are degenerate (all on one line, or repeated)");

  std::vector<cv::Point2d> src(n), dst(n);
  for (std::size_t i = 0; i < n; ++i) {
    src[i] = {image_px[i].x, image_px[i].y};
    dst[i] = {ground_m[i].x, ground_m[i].y};
  }
  std::vector<unsigned char> mask;
  cv::Mat H;
  if (params.method == CalibrationMethod::ransac)
    H = cv::findHomography(src, dst, cv::RANSAC, params.ransac_threshold_m, mask,
                           params.ransac_iterations, params.ransac_confidence);
  else
    H = cv::findHomography(src, dst, 0, 3, mask);
  EMONAV_CHECK(!H.empty(), "calibrate: cv::findHomography found no homography for these "
                               << n << " points (degenerate: three or more on one line?)");
  std::array<double, 9> h{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) h[3 * r + c] = H.at<double>(r, c);
  if (params.method == CalibrationMethod::least_squares || mask.size() != n) mask.assign(n, 1);
  h = refine(h, image_px, ground_m, mask);

  CalibrationResult out;
  out.homography = Homography(h);
  out.points = static_cast<int>(n);
  std::vector<double> err_m;
  double sq_px = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (mask[i] == 0) continue;
    err_m.push_back(norm(out.homography.to_ground(image_px[i]) - ground_m[i]));
    sq_px += abs_sq(out.homography.to_image(ground_m[i]) - image_px[i]);
  }
  out.inliers = static_cast<int>(err_m.size());
  EMONAV_CHECK(out.inliers >= 4,
               "calibrate: only " << out.inliers << " of " << n << " points are inliers (need 4)");
  double sq_m = 0;
  for (double e : err_m) sq_m += e * e;
  const double k = static_cast<double>(err_m.size());
  out.rms_error_m = std::sqrt(sq_m / k);
  out.rms_error_px = std::sqrt(sq_px / k);
  out.max_error_m = *std::max_element(err_m.begin(), err_m.end());
  std::sort(err_m.begin(), err_m.end());
  const std::size_t mid = err_m.size() / 2;
  out.median_error_m = err_m.size() % 2 ? err_m[mid] : 0.5 * (err_m[mid - 1] + err_m[mid]);
  return out;
}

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
