#include "engine/calibration/radius_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "engine/shading/convexity_glow.h"

namespace countershade {
namespace {

constexpr int kProfilePoints = 61;
constexpr int kProfileRows = 21;
constexpr double kPixelBlurPx = 0.55;  // see the header: sqrt(1/12 + 1/6) of a pixel, rounded up
constexpr int kGridRadii = 10;
constexpr double kLogTolerance = 0.005;

double offset_of(const PlateFeature& f, int k) {
  return -f.cell_half_mm + 2 * f.cell_half_mm * k / (kProfilePoints - 1);
}

double row_of(const PlateFeature& f, int j) {
  const double length = f.y1_mm - f.y0_mm;
  return f.y0_mm + length * (0.25 + 0.5 * j / (kProfileRows - 1));
}

/// A profile divided by its mean over the flat border beside the feature.
std::vector<double> normalised(std::vector<double> values, const PlateFeature& f) {
  const double border = f.cell_half_mm - f.width_mm / 2;
  double sum = 0;
  int count = 0;
  for (int k = 0; k < kProfilePoints; ++k) {
    if (std::abs(offset_of(f, k)) > f.width_mm / 2 + 0.5 * border) {
      sum += values[static_cast<std::size_t>(k)];
      ++count;
    }
  }
  const double flat = sum / count;
  for (double& v : values) v = flat > 0 ? v / flat : 0;
  return values;
}

std::vector<double> photo_profile(const PlatePhoto& photo, const PlateFeature& f) {
  std::vector<double> values(kProfilePoints, 0.0);
  for (int k = 0; k < kProfilePoints; ++k)
    for (int j = 0; j < kProfileRows; ++j)
      values[static_cast<std::size_t>(k)] +=
          photo.sample(f.centre_x_mm + offset_of(f, k), row_of(f, j)) / kProfileRows;
  return normalised(std::move(values), f);
}

std::vector<double> model_profile(const PlateModel& model, std::span<const float> shading,
                                  const PlateFeature& f, double blur_mm) {
  // The photo's own blur across the feature, as Gaussian taps at -2 .. 2 sigma.
  constexpr int kTaps = 9;
  double taps[kTaps], weights[kTaps], total = 0;
  for (int g = 0; g < kTaps; ++g) {
    const double u = -2.0 + 4.0 * g / (kTaps - 1);
    taps[g] = u * blur_mm;
    weights[g] = std::exp(-0.5 * u * u);
    total += weights[g];
  }
  std::vector<double> values(kProfilePoints, 0.0);
  for (int k = 0; k < kProfilePoints; ++k) {
    double sum = 0;
    for (int j = 0; j < kProfileRows; ++j)
      for (int g = 0; g < kTaps; ++g)
        sum +=
            weights[g] * model.at(shading, f.centre_x_mm + offset_of(f, k) + taps[g], row_of(f, j));
    values[static_cast<std::size_t>(k)] = sum / (total * kProfileRows);
  }
  return normalised(std::move(values), f);
}

double mean_square_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
  return sum / static_cast<double>(a.size());
}

/// The departure from the flat level with the largest magnitude, signed.
double contrast(const std::vector<double>& profile) {
  double best = 0;
  for (double v : profile)
    if (std::abs(v - 1) > std::abs(best)) best = v - 1;
  return best;
}

struct Evaluation {
  double error = 0;
  std::vector<std::vector<double>> profiles;
  double amplitude[2] = {1, 1};  // grooves, bumps
};

std::size_t row_index(PlateFeature::Kind kind) {
  return kind == PlateFeature::Kind::groove ? 0 : 1;
}

/// Scales each row's predicted departures from the flat by the factor that fits the photo's
/// best (least squares, at least 0), so that only how they vary with width counts.
void fit_amplitudes(const std::vector<PlateFeature>& features,
                    const std::vector<std::vector<double>>& photo, Evaluation& e) {
  double cross[2] = {0, 0}, square[2] = {0, 0};
  for (std::size_t i = 0; i < features.size(); ++i) {
    const std::size_t row = row_index(features[i].kind);
    for (std::size_t k = 0; k < photo[i].size(); ++k) {
      cross[row] += (photo[i][k] - 1) * (e.profiles[i][k] - 1);
      square[row] += (e.profiles[i][k] - 1) * (e.profiles[i][k] - 1);
    }
  }
  for (std::size_t row = 0; row < 2; ++row)
    e.amplitude[row] = square[row] > 0 ? std::max(0.0, cross[row] / square[row]) : 1.0;
  for (std::size_t i = 0; i < features.size(); ++i)
    for (double& v : e.profiles[i]) v = 1 + e.amplitude[row_index(features[i].kind)] * (v - 1);
}

class Objective {
 public:
  Objective(const PlatePhoto& photo, const CalibrationPlate& plate, const PlateModel& model,
            bool free_amplitude, const RunControl& control)
      : plate_(plate), model_(model), control_(control), free_amplitude_(free_amplitude) {
    for (const PlateFeature& f : plate.features) {
      photo_.push_back(photo_profile(photo, f));
      const double mid = (f.y0_mm + f.y1_mm) / 2;
      blur_mm_.push_back(kPixelBlurPx * photo.mm_per_px(f.centre_x_mm, mid));
    }
  }

  Evaluation evaluate(double radius_mm) {
    ++evaluations;
    control_.checkpoint();
    const std::vector<float> shading = model_.shading(radius_mm, control_);
    Evaluation e;
    for (std::size_t i = 0; i < plate_.features.size(); ++i)
      e.profiles.push_back(model_profile(model_, shading, plate_.features[i], blur_mm_[i]));
    if (free_amplitude_) fit_amplitudes(plate_.features, photo_, e);
    for (std::size_t i = 0; i < plate_.features.size(); ++i)
      e.error += mean_square_difference(photo_[i], e.profiles[i]);
    e.error /= static_cast<double>(plate_.features.size());
    return e;
  }

  double error(double log_radius) { return evaluate(std::exp(log_radius)).error; }
  const std::vector<std::vector<double>>& photo() const { return photo_; }
  int evaluations = 0;

 private:
  const CalibrationPlate& plate_;
  const PlateModel& model_;
  const RunControl& control_;
  bool free_amplitude_;
  std::vector<std::vector<double>> photo_;
  std::vector<double> blur_mm_;
};

/// The minimum of a function of log radius: a grid, then golden section around its best.
std::pair<double, bool> search(Objective& objective, double lo, double hi) {
  std::vector<double> grid(kGridRadii), values(kGridRadii);
  for (int i = 0; i < kGridRadii; ++i) {
    grid[i] = lo + (hi - lo) * i / (kGridRadii - 1);
    values[i] = objective.error(grid[i]);
  }
  const int best =
      static_cast<int>(std::min_element(values.begin(), values.end()) - values.begin());
  double a = grid[std::max(best - 1, 0)], b = grid[std::min(best + 1, kGridRadii - 1)];
  const double ratio = (std::sqrt(5.0) - 1) / 2;
  double c = b - ratio * (b - a), d = a + ratio * (b - a);
  double fc = objective.error(c), fd = objective.error(d);
  while (b - a > kLogTolerance) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - ratio * (b - a);
      fc = objective.error(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + ratio * (b - a);
      fd = objective.error(d);
    }
  }
  const double found = (a + b) / 2;
  const bool at_bound = found - lo < 2 * kLogTolerance || hi - found < 2 * kLogTolerance;
  return {found, at_bound};
}

std::string fixed(double v, int digits) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

const char* kind_name(PlateFeature::Kind kind) {
  return kind == PlateFeature::Kind::groove ? "groove" : "bump";
}

}  // namespace

RadiusFit fit_radius(const PlatePhoto& photo, const CalibrationPlate& plate,
                     const RadiusFitOptions& options, const RunControl& control) {
  const PlateModel model(plate, options.model, control);
  return fit_radius(photo, plate, model, options, control);
}

RadiusFit fit_radius(const PlatePhoto& photo, const CalibrationPlate& plate,
                     const PlateModel& model, const RadiusFitOptions& options,
                     const RunControl& control) {
  if (!(options.min_radius_mm > 0 && options.max_radius_mm > options.min_radius_mm))
    throw ParamError("radius_mm", "the search needs 0 < min < max radius");
  Objective objective(photo, plate, model, options.free_amplitude, control);
  const auto [log_radius, at_bound] =
      search(objective, std::log(options.min_radius_mm), std::log(options.max_radius_mm));
  RadiusFit fit;
  fit.radius_mm = std::exp(log_radius);
  fit.walk_radius_mm = fit.radius_mm / GlowModel{}.gaussian_per_walk_radius;
  fit.at_bound = at_bound;
  const Evaluation best = objective.evaluate(fit.radius_mm);
  fit.amplitude_grooves = best.amplitude[0];
  fit.amplitude_bumps = best.amplitude[1];
  double variance = 0;
  for (std::size_t i = 0; i < plate.features.size(); ++i) {
    const std::vector<double>& measured = objective.photo()[i];
    FeatureFit f;
    f.feature = plate.features[i];
    f.rms_error = std::sqrt(mean_square_difference(measured, best.profiles[i]));
    f.contrast_photo = contrast(measured);
    f.contrast_predicted = contrast(best.profiles[i]);
    fit.features.push_back(f);
    variance += mean_square_difference(measured, std::vector<double>(measured.size(), 1.0));
  }
  variance /= static_cast<double>(plate.features.size());
  fit.rms_error = std::sqrt(best.error);
  fit.explained = variance > 0 ? 1 - best.error / variance : 0;
  fit.tone = photo.tone;
  fit.mm_per_px = photo.mm_per_px(plate.width_mm / 2, plate.depth_mm / 2);
  fit.evaluations = objective.evaluations;
  return fit;
}

nlohmann::json to_json(const RadiusFit& fit) {
  nlohmann::json features = nlohmann::json::array();
  for (const FeatureFit& f : fit.features) {
    features.push_back({{"kind", kind_name(f.feature.kind)},
                        {"width_mm", f.feature.width_mm},
                        {"depth_mm", f.feature.depth_mm},
                        {"rms_error", f.rms_error},
                        {"contrast_photo", f.contrast_photo},
                        {"contrast_predicted", f.contrast_predicted}});
  }
  nlohmann::json wedge = nlohmann::json::array();
  for (const WedgeReading& r : fit.tone.wedge)
    wedge.push_back({{"albedo", r.albedo}, {"luminance", r.luminance}});
  return {{"radius_mm", fit.radius_mm},
          {"walk_radius_mm", fit.walk_radius_mm},
          {"rms_error", fit.rms_error},
          {"explained", fit.explained},
          {"at_bound", fit.at_bound},
          {"amplitude", {{"grooves", fit.amplitude_grooves}, {"bumps", fit.amplitude_bumps}}},
          {"evaluations", fit.evaluations},
          {"mm_per_px", fit.mm_per_px},
          {"tone_curve",
           {{"gain", fit.tone.gain},
            {"exponent", fit.tone.exponent},
            {"rms_log_error", fit.tone.rms_log_error},
            {"wedge", wedge}}},
          {"features", features}};
}

std::string to_text(const RadiusFit& fit) {
  std::string text = "scattering radius: " + fixed(fit.radius_mm, 3) +
                     " mm (the engine's Gaussian radius, scattering.radius_mm; a random-walk "
                     "radius of " +
                     fixed(fit.walk_radius_mm, 2) + " mm)\n";
  if (fit.at_bound)
    text +=
        "warning: the best radius is at the end of the search range: the material scatters "
        "more or less than this plate can measure\n";
  text += "fit: rms " + fixed(fit.rms_error, 4) + " of the flat level, " +
          fixed(100 * fit.explained, 1) + " % of the profiles' variance explained, " +
          std::to_string(fit.evaluations) + " radii tried\n";
  text += "model amplitude fitted to the photo: grooves x " + fixed(fit.amplitude_grooves, 2) +
          ", bumps x " + fixed(fit.amplitude_bumps, 2) + " (1: the engine's model as it is)\n";
  text += "photo: " + fixed(fit.mm_per_px, 3) +
          " mm per pixel; tone curve albedo = " + fixed(fit.tone.gain, 3) + " x Y^" +
          fixed(fit.tone.exponent, 3) + " (rms " + fixed(100 * fit.tone.rms_log_error, 1) +
          " % over the wedge)\n";
  text += "feature  width mm  depth mm  contrast photo  model    rms\n";
  for (const FeatureFit& f : fit.features) {
    char line[128];
    std::snprintf(line, sizeof line, "%-7s  %8.2f  %8.2f  %14.4f  %7.4f  %.4f\n",
                  kind_name(f.feature.kind), f.feature.width_mm, f.feature.depth_mm,
                  f.contrast_photo, f.contrast_predicted, f.rms_error);
    text += line;
  }
  return text;
}

}  // namespace countershade
