// Modes as enums (core/enum_names.h): each table names every value once, its names read back to the same
// value, and the parse functions' messages list the choices as the command line prints them.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "core/error.h"
#include "integrators/igi/vpl.h"
#include "integrators/integrator.h"
#include "lights/importance.h"
#include "lights/lightsamplers.h"
#include "render/igi_settings.h"

namespace candela {
namespace {

template <NamedEnum E>
void expect_round_trip(const std::vector<std::string>& expected) {
  EXPECT_EQ(enum_names<E>(), expected);
  std::set<E> values;
  for (const EnumName<E>& n : EnumNames<E>::table) {
    EXPECT_TRUE(values.insert(n.value).second) << n.name << ": a value named twice";
    EXPECT_STREQ(name(n.value), n.name);
    EXPECT_EQ(find_enum<E>(n.name), n.value) << n.name;
  }
  EXPECT_FALSE(find_enum<E>("").has_value());
  EXPECT_FALSE(find_enum<E>("bogus").has_value());
}

TEST(ModeNames, EveryTableRoundTrips) {
  expect_round_trip<IntegratorKind>({"path", "bdpt", "igi"});
  expect_round_trip<LightSamplerKind>({"uniform", "power", "bvh", "importance", "importance-bvh", "cache"});
  expect_round_trip<ImportanceMode>({"unbiased", "threshold"});
  expect_round_trip<ImportanceBVHWeights>({"visibility", "share"});
  expect_round_trip<VplPdf>({"importance", "power"});
  expect_round_trip<VplCounts>({"dither", "diffusion"});
}

TEST(ModeNames, ParseErrorsListTheChoices) {
  EXPECT_EQ(parse_integrator("bdpt"), IntegratorKind::Bdpt);
  EXPECT_EQ(parse_light_sampler("importance-bvh"), LightSamplerKind::ImportanceBvh);
  try {
    parse_integrator("magic");
    FAIL() << "no error for an unknown integrator";
  } catch (const UserError& e) {
    EXPECT_STREQ(e.what(), "unknown integrator 'magic' (choose one of: path, bdpt, igi)");
  }
  try {
    parse_light_sampler("Power");  // names are exact
    FAIL() << "no error for an unknown light sampler";
  } catch (const UserError& e) {
    EXPECT_STREQ(e.what(), "unknown light sampler 'Power' (choose one of: uniform, power, bvh, importance, importance-bvh, cache)");
  }
}

// An IGI mode's unknown name is told in field order with the range problems, as a setting outside its
// range is: the first problem of visit_igi_fields' order wins.
TEST(ModeNames, IgiBadNamesAreToldInFieldOrder) {
  IgiSettings s;
  std::optional<IgiBadName> bad;
  size_t index = 0, pdf_index = 0, counts_index = 0;
  IgiField counts_field{}, pdf_field{};
  visit_igi_fields(s, [&](const auto&, const IgiField& field) {
    if (std::string_view(field.key) == "vpl_pdf") pdf_index = index, pdf_field = field;
    if (std::string_view(field.key) == "vpl_counts") counts_index = index, counts_field = field;
    ++index;
  });
  read_igi_name("diffusion", s.vpl_counts, counts_field, counts_index, bad);
  EXPECT_EQ(s.vpl_counts, VplCounts::ErrorDiffusion);
  EXPECT_FALSE(bad.has_value());
  read_igi_name("x", s.vpl_counts, counts_field, counts_index, bad);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(s.vpl_counts, VplCounts::ErrorDiffusion) << "a bad name leaves the value";
  read_igi_name("y", s.vpl_pdf, pdf_field, pdf_index, bad);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->problem.what, "'y' must be 'importance' or 'power'") << "the earlier setting's name is kept";
  try {
    validate_igi_settings(s, bad);
    FAIL() << "no error for a bad name";
  } catch (const UserError& e) {
    EXPECT_STREQ(e.what(), "--vpl-pdf: 'y' must be 'importance' or 'power'");
  }
  s.vpl_paths = 0;  // before vpl_pdf in field order
  try {
    validate_igi_settings(s, bad);
    FAIL() << "no error for vpl_paths 0";
  } catch (const UserError& e) {
    EXPECT_STREQ(e.what(), "--vpl-paths: 0 must be between 1 and 1048576");
  }
}

}  // namespace
}  // namespace candela
