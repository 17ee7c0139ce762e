#include "engine/calibration/plate_photo.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>

namespace countershade {
namespace {

double grey(const Rgb8& p) {  // encoded luminance, enough to tell dark from light
  return (0.2126 * p.r + 0.7152 * p.g + 0.0722 * p.b) / 255.0;
}

std::string fixed(double v, int digits = 3) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

struct Blob {
  double area = 0, sum_x = 0, sum_y = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool touches_border = false;
  Point2 centre() const { return {sum_x / area, sum_y / area}; }
};

/// Connected regions (4-neighbours) of pixels darker than threshold.
std::vector<Blob> dark_blobs(const Image& image, double threshold) {
  const int w = image.width(), h = image.height();
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  const auto at = [w](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
  };
  std::vector<Blob> blobs;
  std::vector<std::pair<int, int>> stack;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (seen[at(x, y)] || grey(image.at(x, y)) >= threshold) continue;
      Blob blob{0, 0, 0, x, y, x, y, false};
      seen[at(x, y)] = 1;
      stack.assign(1, {x, y});
      while (!stack.empty()) {
        const auto [px, py] = stack.back();
        stack.pop_back();
        blob.area += 1;
        blob.sum_x += px;
        blob.sum_y += py;
        blob.x0 = std::min(blob.x0, px);
        blob.x1 = std::max(blob.x1, px);
        blob.y0 = std::min(blob.y0, py);
        blob.y1 = std::max(blob.y1, py);
        if (px == 0 || py == 0 || px == w - 1 || py == h - 1) blob.touches_border = true;
        const std::pair<int, int> next[] = {{px + 1, py}, {px - 1, py}, {px, py + 1}, {px, py - 1}};
        for (const auto& [nx, ny] : next) {
          if (!image.contains(nx, ny) || seen[at(nx, ny)]) continue;
          if (grey(image.at(nx, ny)) >= threshold) continue;
          seen[at(nx, ny)] = 1;
          stack.emplace_back(nx, ny);
        }
      }
      blobs.push_back(blob);
    }
  }
  return blobs;
}

/// A dark square seen from above: compact, roughly as wide as tall, inside the picture.
bool looks_like_fiducial(const Blob& b) {
  const double bw = b.x1 - b.x0 + 1, bh = b.y1 - b.y0 + 1;
  return !b.touches_border && b.area >= 9 && bw / bh > 0.5 && bw / bh < 2.0 &&
         b.area / (bw * bh) > 0.45;
}

/// The four fiducial centres in counter-clockwise order seen with y up, starting from the one
/// towards the bottom left of the picture.
std::array<Point2, 4> find_fiducials(const Image& image, const std::string& what) {
  std::vector<double> values;
  values.reserve(image.pixels().size());
  for (const Rgb8& p : image.pixels()) values.push_back(grey(p));
  const auto p90 = values.begin() + static_cast<std::ptrdiff_t>(values.size() * 9 / 10);
  std::nth_element(values.begin(), p90, values.end());
  if (*p90 < 0.05)
    throw PhotoError(what + ": the picture is almost black (90th percentile " + fixed(*p90) +
                     "): no plate to find");
  // The plate's base is the largest light area; its fiducials are printed black and its darkest
  // wedge step at 0.2, well above a quarter of the base's value in any tone curve we accept.
  const double threshold = 0.25 * *p90;
  std::vector<Blob> blobs = dark_blobs(image, threshold);
  std::erase_if(blobs, [](const Blob& b) { return !looks_like_fiducial(b); });
  std::sort(blobs.begin(), blobs.end(),
            [](const Blob& a, const Blob& b) { return a.area > b.area; });
  if (blobs.size() < 4) {
    std::string found;
    for (const Blob& b : blobs)
      found += " (" + fixed(b.centre().x, 0) + ", " + fixed(b.centre().y, 0) + ")";
    throw PhotoError(what + ": found " + std::to_string(blobs.size()) +
                     " of the plate's 4 fiducials (dark squares in its corners, darker than " +
                     fixed(threshold) + ")" + (found.empty() ? "" : " at pixels" + found) +
                     "; the whole plate must be in the picture, evenly lit, seen from above");
  }
  blobs.resize(4);
  if (blobs[3].area < 0.25 * blobs[0].area)
    throw PhotoError(what + ": the four darkest squares differ too much in size (" +
                     fixed(blobs[0].area, 0) + " and " + fixed(blobs[3].area, 0) +
                     " pixels) to be the plate's fiducials");
  Point2 mean;
  for (const Blob& b : blobs) {
    mean.x += b.centre().x / 4;
    mean.y += b.centre().y / 4;
  }
  std::array<std::pair<double, Point2>, 4> by_angle;
  for (std::size_t i = 0; i < 4; ++i) {
    const Point2 c = blobs[i].centre();
    by_angle[i] = {std::atan2(-(c.y - mean.y), c.x - mean.x), c};  // y up
  }
  std::sort(by_angle.begin(), by_angle.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::array<Point2, 4> out;
  for (std::size_t i = 0; i < 4; ++i) out[i] = by_angle[i].second;
  return out;
}

/// Bilinear sample of one channel-decoded luminance at a pixel position.
double decoded_luminance(const Image& image, Point2 p) {
  const double fx = std::clamp(p.x, 0.0, image.width() - 1.0);
  const double fy = std::clamp(p.y, 0.0, image.height() - 1.0);
  const int x0 = std::min(static_cast<int>(fx), image.width() - 2 < 0 ? 0 : image.width() - 2);
  const int y0 = std::min(static_cast<int>(fy), image.height() - 2 < 0 ? 0 : image.height() - 2);
  const int x1 = std::min(x0 + 1, image.width() - 1), y1 = std::min(y0 + 1, image.height() - 1);
  const double tx = fx - x0, ty = fy - y0;
  const auto lum = [&](int x, int y) {
    const Rgb8& c = image.at(x, y);
    return 0.2126 * srgb_to_linear(c.r / 255.0) + 0.7152 * srgb_to_linear(c.g / 255.0) +
           0.0722 * srgb_to_linear(c.b / 255.0);
  };
  return (1 - ty) * ((1 - tx) * lum(x0, y0) + tx * lum(x1, y0)) +
         ty * ((1 - tx) * lum(x0, y1) + tx * lum(x1, y1));
}

/// Mean decoded luminance over the middle 60 % of a plate rectangle; also whether any pixel
/// there is clipped white.
std::pair<double, bool> read_area(const Image& image, const Homography& h, const PlateRect& r) {
  constexpr int kSamples = 15;
  double sum = 0;
  bool clipped = false;
  for (int j = 0; j < kSamples; ++j) {
    for (int i = 0; i < kSamples; ++i) {
      const double x = r.x0 + (r.x1 - r.x0) * (0.2 + 0.6 * i / (kSamples - 1));
      const double y = r.y0 + (r.y1 - r.y0) * (0.2 + 0.6 * j / (kSamples - 1));
      const Point2 p = h.apply({x, y});
      sum += decoded_luminance(image, p);
      const int px = std::clamp(static_cast<int>(std::lround(p.x)), 0, image.width() - 1);
      const int py = std::clamp(static_cast<int>(std::lround(p.y)), 0, image.height() - 1);
      const Rgb8& c = image.at(px, py);
      if (std::max({c.r, c.g, c.b}) >= 254) clipped = true;
    }
  }
  return {sum / (kSamples * kSamples), clipped};
}

struct WedgeRead {
  std::vector<WedgeReading> steps;
  std::vector<bool> clipped;
  int rises = 0;  // consecutive steps that read brighter
};

WedgeRead read_wedge(const Image& image, const Homography& h, const CalibrationPlate& plate) {
  WedgeRead out;
  for (const WedgeStep& step : plate.wedge) {
    const auto [luminance, clipped] = read_area(image, h, step.area);
    if (!out.steps.empty() && luminance > out.steps.back().luminance) ++out.rises;
    out.steps.push_back({step.albedo, luminance});
    out.clipped.push_back(clipped);
  }
  return out;
}

ToneCurve fit_tone_curve(const WedgeRead& wedge, const std::string& what) {
  const auto describe = [&] {
    std::string text;
    for (const WedgeReading& r : wedge.steps)
      text += " " + fixed(r.albedo, 2) + " -> " + fixed(r.luminance, 4) + ";";
    return text;
  };
  for (std::size_t i = 0; i < wedge.steps.size(); ++i) {
    if (wedge.clipped[i])
      throw PhotoError(what + ": the wedge step of albedo " + fixed(wedge.steps[i].albedo, 2) +
                       " is clipped white; expose the photo darker");
    if (wedge.steps[i].luminance < 1e-4)
      throw PhotoError(what + ": the wedge step of albedo " + fixed(wedge.steps[i].albedo, 2) +
                       " reads black; expose the photo brighter");
  }
  if (wedge.rises != static_cast<int>(wedge.steps.size()) - 1)
    throw PhotoError(what +
                     ": the grey wedge is not monotonic (printed albedo -> decoded "
                     "luminance:" +
                     describe() + " each step should read brighter than the one before)");
  // log a = log gain + exponent log Y, least squares.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(wedge.steps.size());
  for (const WedgeReading& r : wedge.steps) {
    const double x = std::log(r.luminance), y = std::log(r.albedo);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  ToneCurve tone;
  tone.exponent = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  tone.gain = std::exp((sy - tone.exponent * sx) / n);
  double squares = 0;
  for (const WedgeReading& r : wedge.steps) {
    const double e = std::log(r.albedo) - std::log(tone.linear(r.luminance));
    squares += e * e;
  }
  tone.rms_log_error = std::sqrt(squares / n);
  tone.wedge = wedge.steps;
  return tone;
}

}  // namespace

double srgb_to_linear(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}

double linear_to_srgb(double linear) {
  linear = std::clamp(linear, 0.0, 1.0);
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
}

double ToneCurve::linear(double luminance) const {
  return gain * std::pow(std::max(luminance, 0.0), exponent);
}

double PlatePhoto::sample(double x_mm, double y_mm) const {
  return tone.linear(decoded_luminance(image, plate_to_image.apply({x_mm, y_mm})));
}

double PlatePhoto::mm_per_px(double x_mm, double y_mm) const {
  const Point2 a = plate_to_image.apply({x_mm, y_mm});
  const Point2 b = plate_to_image.apply({x_mm + 1, y_mm});
  const Point2 c = plate_to_image.apply({x_mm, y_mm + 1});
  const double px_per_mm =
      (std::hypot(b.x - a.x, b.y - a.y) + std::hypot(c.x - a.x, c.y - a.y)) / 2;
  return 1 / px_per_mm;
}

PlatePhoto register_plate_photo(Image image, const CalibrationPlate& plate,
                                const std::string& what) {
  if (image.width() < 32 || image.height() < 32)
    throw PhotoError(what + ": " + std::to_string(image.width()) + " x " +
                     std::to_string(image.height()) + " pixels is too small for a plate photo");
  const std::array<Point2, 4> found = find_fiducials(image, what);
  std::array<Point2, 4> plate_points;
  for (std::size_t i = 0; i < 4; ++i)
    plate_points[i] = {plate.fiducials[i].centre_x(), plate.fiducials[i].centre_y()};
  // The four quarter turns: the one whose wedge rises most is the photo's orientation.
  PlatePhoto best;
  WedgeRead best_wedge;
  int best_rises = -1;
  for (std::size_t turn = 0; turn < 4; ++turn) {
    std::array<Point2, 4> image_points;
    for (std::size_t i = 0; i < 4; ++i) image_points[i] = found[(i + turn) % 4];
    const Homography h = Homography::from_points(plate_points, image_points);
    WedgeRead wedge = read_wedge(image, h, plate);
    if (wedge.rises > best_rises) {
      best_rises = wedge.rises;
      best.plate_to_image = h;
      best.fiducials_px = image_points;
      best_wedge = std::move(wedge);
    }
  }
  best.tone = fit_tone_curve(best_wedge, what);
  best.image = std::move(image);
  return best;
}

}  // namespace countershade
