// Instant Global Illumination's settings (--integrator igi, walk, view; render/frame_renderer.h) and the
// one list of them, visit_igi_fields, which everything that names, checks, sends or saves a setting
// goes through: the command line (add_igi_options, apps/candela/walk.cpp), the range checks
// (validate_igi_settings), the wire to other ranks (render/frame_mirror.cpp) and the "igi" object of
// view files (apps/candela/view_state.cpp). A new setting is one member below and one line in the list.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/enum_names.h"
#include "integrators/igi/vpl.h"

namespace candela {

// Which lights start the VPL paths (--vpl-pdf): the view-importance PDF (Wald et al. 2003) or their
// power (the 2002 system).
enum class VplPdf : uint8_t { Importance, Power };
template <>
struct EnumNames<VplPdf> {
  static constexpr std::array<EnumName<VplPdf>, 2> table{{{VplPdf::Importance, "importance"}, {VplPdf::Power, "power"}}};
};

// Instant Global Illumination (--integrator igi; render/frame_renderer.h). Defaults measured in
// docs/BENCHMARKS.md.
struct IgiSettings {
  uint32_t vpl_paths = 32;           // light paths per frame over all interleave sets (each leaves ~3 VPLs)
  uint32_t vpl_direct = 48;          // light VPLs per frame dealt on their own (direct light; 0: each path's first VPL)
  VplPdf vpl_pdf = VplPdf::Importance;  // which lights start paths: "importance" (2003) or "power" (the 2002 system)
  int interleave = 3;                // N x N VPL sets: 1, 3 or 5
  bool filter = true;                // discontinuity filter over each N x N block
  float clamp_distance = 0.1f;       // metres: a VPL's squared distance is clamped below by its square (0: off)
  uint32_t estimate_paths = 4096;    // estimation paths per frame, from a hashed share of the pixels (any resolution)
  double estimate_fraction = 0;      // > 0: this share of the pixels instead of estimate_paths
  double alpha = 0.1;                // temporal smoothing: P_new = alpha P_est + (1 - alpha) P_old
  double estimate_floor = 0.1;       // estimation light choice: weight of the base distribution (every light > 0)
  bool estimate_cache = true;        // the estimate picks lights with a light cache learnt (and smoothed) frame by frame
  double vpl_temper = 0.5;           // VPL distribution ~ P^temper, so small lights keep VPLs at low budgets
  double vpl_threshold = 1e-3;       // lights whose PDF is below this get VPLs from the floor only (no tempering of the tail)
  double vpl_floor = 0.02;           // VPL distribution: weight of the base distribution (half power, half uniform)
  double vpl_whole = 0.01;           // lights with at least this share of the PDF get a whole path first (and keep
                                     // it while the budget's bound allows), when there are more active lights than paths
  double vpl_hold = 0.25;            // a light's VPL count is dealt from the share it had when its count was last
                                     // decided while its share stays within this fraction of it (0: every frame)
  bool fast_attack = true;           // while the view moves, a light whose fresh estimate is significantly above its
                                     // smoothed share is lifted to it at once (a room's lights arrive in a frame)
  bool still_average = true;         // while pose and scene stay the same, the estimate averages frames (alpha falls
                                     // as 1 / (1 / alpha + k)): the PDF, and so the VPLs, settle
  VplCounts vpl_counts = VplCounts::Dithered;  // per-light dithered rounding, or "diffusion" (error diffusion, as the paper)
  uint32_t clusters = 0;             // > 0: deal paths over this many clusters of the light BVH (0: per light)
  uint32_t vpl_accept = 1;           // > 1: trace this many times the paths and keep the VPLs by what they add to
                                     // the view (Georgiev & Slusallek 2010; integrators/igi/vpl_accept.h)
  double vpl_accept_min = 0.5;       // with vpl_accept k: a VPL that no view point sees is kept with chance this / k
  bool refine = false;               // average fresh VPL sets while pose and scene stay unchanged
  bool reuse = false;                // temporal reuse: the previous frames' filtered irradiance reprojected through the
                                     // G-buffer and blended in, the interleave sets rotated and the pixels jittered
  int reuse_frames = 8;              // while moving, the history holds at most this many frames
  bool reseed_vpls = false;          // new VPLs every frame (the flicker baseline of the benchmarks)
  int warmup = 8;                    // render --integrator igi: frames before the one kept
};

// A setting's valid values, and how a value outside them is told (igi_range_problem).
struct IgiRange {
  enum class Kind : uint8_t {
    Any,       // every value of its type
    Between,   // integers lo to hi: "0 must be between 1 and 1048576"
    Interval,  // numbers in [lo, hi], (lo, hi] or [lo, hi), NaN outside: "0 must be in (0, 1]"
    Distance,  // a finite number >= 0: "-1 must be a finite distance >= 0"
    AtMost,    // at most hi, which the message calls hi_name: "67108865 is more than 2^26"
    OneOf,     // one of choices: "4 must be 1, 3 or 5" (an enum's names: igi_name_problem)
  };
  Kind kind = Kind::Any;
  double lo = 0, hi = 0;
  bool lo_open = false, hi_open = false;
  const char* hi_name = "";
  std::array<const char*, 3> choices{};  // OneOf: up to three, the unused ones null
};

constexpr IgiRange make_range(IgiRange::Kind kind, double lo, double hi, bool lo_open = false, bool hi_open = false) {
  IgiRange r;
  r.kind = kind;
  r.lo = lo;
  r.hi = hi;
  r.lo_open = lo_open;
  r.hi_open = hi_open;
  return r;
}
constexpr IgiRange between(double lo, double hi) { return make_range(IgiRange::Kind::Between, lo, hi); }
constexpr IgiRange closed(double lo, double hi) { return make_range(IgiRange::Kind::Interval, lo, hi); }  // [lo, hi]
constexpr IgiRange open_closed(double lo, double hi) { return make_range(IgiRange::Kind::Interval, lo, hi, true); }  // (lo, hi]
constexpr IgiRange closed_open(double lo, double hi) {  // [lo, hi)
  return make_range(IgiRange::Kind::Interval, lo, hi, false, true);
}
constexpr IgiRange at_most(double hi, const char* name) {
  IgiRange r = make_range(IgiRange::Kind::AtMost, 0, hi);
  r.hi_name = name;
  return r;
}
constexpr IgiRange one_of(const char* a, const char* b, const char* c = nullptr) {
  IgiRange r;
  r.kind = IgiRange::Kind::OneOf;
  r.choices = {a, b, c};
  return r;
}
inline constexpr IgiRange kAnyValue{};
inline constexpr IgiRange kDistance = make_range(IgiRange::Kind::Distance, 0, 0);

// How a setting is given on the command line.
enum class IgiFlag : uint8_t {
  Value,  // OPTION VALUE, its default shown in --help
  Off,    // a flag that switches a setting on by default off (--no-filter)
  On,     // a flag that switches a setting off by default on (--refine)
};

// What names and bounds one setting (its default and its meaning are the member's, above).
struct IgiField {
  const char* key;     // the key in a view file's "igi" object; "" when view files do not hold it
  bool key_required;   // a view file must hold the key (the others came later: older views lack them)
  const char* option;  // the command-line option; its messages name it ("--vpl-paths: 0 must be ...")
  IgiFlag flag;
  const char* help;
  IgiRange range;
};

// Calls visit(value, field) for every setting of `s` (IgiSettings, const or not) in one fixed order:
// the order of --help, of the wire, and of the checks.
template <class Settings, class Visitor>
void visit_igi_fields(Settings& s, Visitor&& visit) {
  using F = IgiFlag;
  visit(s.vpl_paths, IgiField{"vpl_paths", true, "--vpl-paths", F::Value,
                              "IGI: light paths per frame (each leaves a VPL per diffuse hit)", between(1, 1 << 20)});
  visit(s.vpl_direct, IgiField{"vpl_direct", false, "--vpl-direct", F::Value,
                                "IGI: light VPLs per frame dealt apart from the paths, direct light (0: the paths' own)",
                                between(0, 1 << 20)});
  visit(s.vpl_pdf, IgiField{"vpl_pdf", true, "--vpl-pdf", F::Value,
                            "IGI: which lights start paths: importance (2003) or power (2002)", kAnyValue});
  visit(s.interleave, IgiField{"interleave", true, "--interleave", F::Value, "IGI: N x N interleaved VPL sets (1, 3 or 5)",
                               one_of("1", "3", "5")});
  visit(s.filter, IgiField{"filter", true, "--no-filter", F::Off, "IGI: no discontinuity filter", kAnyValue});
  visit(s.clamp_distance, IgiField{"clamp_distance", true, "--vpl-clamp", F::Value,
                                   "IGI: VPL distance clamp in metres (0: off, unbiased)", kDistance});
  visit(s.estimate_paths, IgiField{"estimate_paths", false, "--estimate-paths", F::Value,
                                   "IGI: estimation paths per frame (from the frame's primary hits)", at_most(1 << 26, "2^26")});
  visit(s.estimate_fraction, IgiField{"estimate_fraction", true, "--estimate-fraction", F::Value,
                                      "IGI: share of pixels tracing an estimation path (overrides --estimate-paths)",
                                      closed(0, 1)});
  visit(s.alpha, IgiField{"alpha", true, "--alpha", F::Value, "IGI: temporal smoothing of the light PDF (1: no smoothing)",
                          open_closed(0, 1)});
  visit(s.estimate_floor, IgiField{"estimate_floor", true, "--estimate-floor", F::Value,
                                   "IGI: estimation light choice, weight of the base distribution", open_closed(0, 1)});
  visit(s.estimate_cache, IgiField{"estimate_cache", false, "--estimate-cache", F::Value,
                                   "IGI: the estimate picks lights with a light cache learnt frame by frame (else the PDF "
                                   "and the BVH)",
                                   kAnyValue});
  visit(s.vpl_temper, IgiField{"vpl_temper", true, "--vpl-temper", F::Value, "IGI: VPL distribution ~ PDF^temper",
                               open_closed(0, 1)});
  visit(s.vpl_threshold, IgiField{"vpl_threshold", true, "--vpl-threshold", F::Value,
                                  "IGI: lights below this PDF get VPLs from the floor only", closed_open(0, 1)});
  visit(s.vpl_floor, IgiField{"vpl_floor", true, "--vpl-floor", F::Value,
                              "IGI: VPL distribution, weight of the base distribution", closed(0, 1)});
  visit(s.vpl_whole, IgiField{"vpl_whole", false, "--vpl-whole", F::Value,
                              "IGI: lights with this share of the PDF get a whole path first", open_closed(0, 1)});
  visit(s.vpl_hold, IgiField{"vpl_hold", false, "--vpl-hold", F::Value,
                             "IGI: a light keeps the share its VPL count was dealt from while within this fraction",
                             closed_open(0, 1)});
  visit(s.fast_attack, IgiField{"fast_attack", false, "--no-fast-attack", F::Off,
                                "IGI: no fast attack (lights newly significant in the estimate rise with the smoothing only)",
                                kAnyValue});
  visit(s.still_average, IgiField{"still_average", false, "--no-still-average", F::Off,
                                  "IGI: keep smoothing with --alpha at a still view instead of averaging the estimate",
                                  kAnyValue});
  visit(s.vpl_counts, IgiField{"vpl_counts", true, "--vpl-counts", F::Value,
                               "IGI: paths per light by 'dither' (stable) or 'diffusion' (error diffusion)",
                               kAnyValue});
  visit(s.clusters, IgiField{"clusters", true, "--vpl-clusters", F::Value,
                             "IGI: deal paths over this many light-BVH clusters (0: per light)", kAnyValue});
  visit(s.vpl_accept, IgiField{"vpl_accept", false, "--vpl-accept", F::Value,
                               "IGI: trace this many times the paths, keep VPLs by their contribution to the view (1: off)",
                               between(1, 64)});
  visit(s.vpl_accept_min, IgiField{"vpl_accept_min", false, "--vpl-accept-min", F::Value,
                                   "IGI: with --vpl-accept K, a VPL no view point sees is kept with chance this / K", open_closed(0, 1)});
  visit(s.refine, IgiField{"", false, "--refine", F::On, "IGI: average fresh VPL sets while nothing changes", kAnyValue});
  visit(s.reuse, IgiField{"reuse", false, "--reuse", F::Value,
                          "IGI: temporal reuse (the previous frames' irradiance reprojected, interleave sets rotated, "
                          "pixels jittered)",
                          kAnyValue});
  visit(s.reuse_frames, IgiField{"reuse_frames", false, "--reuse-frames", F::Value,
                                 "IGI: while moving, frames the reused history holds at most", between(1, 255)});
  visit(s.reseed_vpls, IgiField{"", false, "--reseed-vpls", F::On, "IGI: new VPLs every frame (flicker baseline)", kAnyValue});
  visit(s.warmup, IgiField{"warmup", true, "--igi-warmup", F::Value, "render --integrator igi: frames before the one kept",
                           between(0, 100000)});
}

// Why `value` is outside `range` ("0 must be between 1 and 1048576", the value as its type prints), or
// "" when it is inside. For the types of IgiSettings' members (an enum setting is always inside: its
// names are checked where they are read, igi_name_problem).
template <class T>
std::string igi_range_problem(const IgiRange& range, const T& value);

// A setting with a problem: its field and the problem.
struct IgiProblem {
  IgiField field;
  std::string what;
};

// Why `text` names none of an enum setting's `names` ("'x' must be 'dither' or 'diffusion'").
std::string igi_name_problem(std::string_view text, const std::vector<std::string>& names);

// A name read for an enum setting that is none of its table's: the setting's index in visit_igi_fields'
// order and the problem. Kept where the settings are read (the command line, a view file) and told
// when they are checked, in field order with the range problems, as a setting outside its range is.
struct IgiBadName {
  size_t index;
  IgiProblem problem;
};

// Reads the setting at `index` (an enum E) from its name into `value`; a name outside E's table leaves
// `value` as it is and is kept in `bad_name` unless a setting before it already is.
template <NamedEnum E>
void read_igi_name(std::string_view text, E& value, const IgiField& field, size_t index, std::optional<IgiBadName>& bad_name) {
  if (const std::optional<E> named = find_enum<E>(text)) value = *named;
  else if (!bad_name || index < bad_name->index) bad_name = IgiBadName{index, IgiProblem{field, igi_name_problem(text, enum_names<E>())}};
}

// The first problem in visit_igi_fields' order: a setting outside its range, or `bad_name` at its setting.
std::optional<IgiProblem> igi_settings_problem(const IgiSettings& s, const std::optional<IgiBadName>& bad_name = {});

// The IGI options every command takes, checked: throws UserError naming the option
// ("--vpl-paths: 0 must be between 1 and 1048576").
void validate_igi_settings(const IgiSettings& s, const std::optional<IgiBadName>& bad_name = {});

}  // namespace candela
