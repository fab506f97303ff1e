#include "lights/importance.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/files.h"

namespace candela {

void LightImportance::merge(const LightImportance& o) {
  CANDELA_CHECK(o.light_count() == light_count());
  paths += o.paths;
  for (size_t i = 0; i < sum.size(); ++i) {
    sum[i] += o.sum[i];
    sum_sq[i] += o.sum_sq[i];
    samples[i] += o.samples[i];
    nee_visible[i] += o.nee_visible[i];
    nee_unoccluded[i] += o.nee_unoccluded[i];
  }
}

double LightImportance::total() const {
  double t = 0;
  for (double s : sum) t += s;
  return t;
}

double LightImportance::share(uint32_t light) const {
  double t = total();
  return t > 0 ? sum[light] / t : 0.0;
}

double LightImportance::visibility(uint32_t light) const {
  return nee_unoccluded[light] > 0 ? nee_visible[light] / nee_unoccluded[light] : -1.0;
}

void LightImportance::save(const std::string& path) const {
  nlohmann::json j;
  j["format"] = "candela-light-importance-1";
  j["paths"] = paths;
  j["lights"] = light_count();
  const double t = total();
  j["total"] = t;
  nlohmann::json per = nlohmann::json::array();
  for (size_t i = 0; i < light_count(); ++i)
    per.push_back({{"share", t > 0 ? sum[i] / t : 0.0}, {"sum", sum[i]}, {"sum_sq", sum_sq[i]}, {"samples", samples[i]},
                   {"nee_visible", nee_visible[i]}, {"nee_unoccluded", nee_unoccluded[i]}});
  j["per_light"] = per;
  write_file_atomic(path, j.dump(1) + "\n");
}

LightImportance LightImportance::load(const std::string& path, size_t expected_lights) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw_user_error("{}: cannot read the importance estimate: no such file", path);
  if (!std::filesystem::is_regular_file(path, ec))
    throw_user_error("{}: cannot read the importance estimate: not a regular file", path);
  std::ifstream in(path);
  if (!in) throw_user_error("{}: cannot read the importance estimate", path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw_user_error("{}: malformed importance estimate: {}", path, e.what());
  }
  try {
    if (j.value("format", "") != "candela-light-importance-1")
      throw_user_error("{}: not a Candela importance estimate (format 'candela-light-importance-1')", path);
    const auto& per = j.at("per_light");
    if (!per.is_array() || per.size() != expected_lights)
      throw_user_error("{}: estimate has {} lights, the scene has {}", path, per.is_array() ? per.size() : 0,
                       expected_lights);
    LightImportance est(expected_lights);
    // Counts must be non-negative integers (nlohmann would wrap -1 into 2^64 - 1)
    auto count = [&](const nlohmann::json& v, const char* field, size_t light) {
      if (!v.is_number_unsigned())
        throw_user_error("{}: {}{} must be a non-negative integer", path,
                         light == size_t(-1) ? std::string() : fmt::format("per_light[{}].", light), field);
      return v.get<uint64_t>();
    };
    est.paths = count(j.at("paths"), "paths", size_t(-1));
    for (size_t i = 0; i < expected_lights; ++i) {
      const auto& l = per[i];
      est.samples[i] = count(l.at("samples"), "samples", i);
      est.sum[i] = l.at("sum").get<double>();
      est.sum_sq[i] = l.at("sum_sq").get<double>();
      est.nee_visible[i] = l.at("nee_visible").get<double>();
      est.nee_unoccluded[i] = l.at("nee_unoccluded").get<double>();
      // Sums the light sampler's float weights can hold, and a visible credit that is part of the
      // unoccluded one (a visibility above 1 is not an estimate)
      constexpr double kMax = 1e30;
      for (double v : {est.sum[i], est.sum_sq[i], est.nee_visible[i], est.nee_unoccluded[i]})
        if (!(v >= 0 && v <= kMax))
          throw_user_error("{}: per_light[{}] has a negative, non-finite or too large value (the limit is {:g})", path, i, kMax);
      if (est.nee_visible[i] > est.nee_unoccluded[i] * (1 + 1e-6) + 1e-12)
        throw_user_error("{}: per_light[{}]: nee_visible {:g} exceeds nee_unoccluded {:g}", path, i, est.nee_visible[i],
                         est.nee_unoccluded[i]);
    }
    return est;
  } catch (const nlohmann::json::exception& e) {
    throw_user_error("{}: malformed importance estimate: {}", path, e.what());
  }
}

namespace {

// Normalised copy of `base`, or uniform when it sums to zero.
std::vector<double> normalised(std::span<const float> base) {
  std::vector<double> p(base.size(), 0.0);
  double t = 0;
  for (float b : base) t += std::max(0.0, double(b));
  for (size_t i = 0; i < base.size(); ++i) p[i] = t > 0 ? std::max(0.0, double(base[i])) / t : 1.0 / double(base.size());
  return p;
}

ImportanceWeights finish(std::vector<double> w) {
  ImportanceWeights r;
  r.weights.reserve(w.size());
  for (double x : w) {
    r.weights.push_back(float(x));
    if (r.weights.back() > 0) ++r.active;
  }
  return r;
}

}  // namespace

ImportanceWeights importance_weights(const LightImportance& est, std::span<const float> base,
                                     const ImportanceOptions& options) {
  CANDELA_CHECK(base.size() == est.light_count());
  const size_t n = est.light_count();
  const std::vector<double> pb = normalised(base);
  const double total = est.total();
  if (!(total > 0)) return finish(pb);  // nothing credited (dark view): fall back to the base

  std::vector<double> w(n);
  double cut = 0;
  for (size_t i = 0; i < n; ++i) {
    double s = est.sum[i] / total;
    if (options.mode == ImportanceMode::Unbiased) {
      // Wald et al. 2003 sec. 4 step 2: a floor keeps every contributing light sampled (unbiased).
      w[i] = (1.0 - double(options.floor)) * s + double(options.floor) * pb[i];
    } else if (s >= double(options.threshold) && s > 0) {
      w[i] = s;
    } else {
      w[i] = 0;
      cut += s;
    }
  }
  ImportanceWeights r = finish(std::move(w));
  r.cut_share = cut;
  if (r.active == 0) return finish(pb);
  return r;
}

ImportanceWeights visibility_weights(const LightImportance& est, std::span<const float> power,
                                     const ImportanceOptions& options) {
  CANDELA_CHECK(power.size() == est.light_count());
  const size_t n = est.light_count();
  const double total = est.total();
  std::vector<double> w(n);
  double cut = 0;
  for (size_t i = 0; i < n; ++i) {
    const double p = std::max(0.0, double(power[i]));
    // Visibility from this view: the share of the unoccluded next-event contribution that got through.
    const double s = total > 0 ? est.sum[i] / total : 0.0;
    double v = est.visibility(uint32_t(i));
    // Credited only through BSDF-sampled hits (never a visible next-event sample): it is seen, so
    // count it as visible; never credited and never sampled: invisible, the floor covers it.
    if (v <= 0) v = s > 0 ? 1.0 : 0.0;
    if (options.mode == ImportanceMode::Unbiased) {
      w[i] = p * ((1.0 - double(options.floor)) * v + double(options.floor));
    } else if (s >= double(options.threshold) && s > 0) {
      w[i] = p * v;
    } else {
      w[i] = 0;
      cut += s;
    }
  }
  ImportanceWeights r = finish(std::move(w));
  r.cut_share = cut;
  if (r.active == 0 || !(total > 0)) {
    ImportanceWeights fb = finish(std::vector<double>(power.begin(), power.end()));
    return fb;
  }
  return r;
}

}  // namespace candela
