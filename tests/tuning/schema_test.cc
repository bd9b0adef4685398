// The tables that describe settings and registries once: every runtime setting survives the
// controller document (YAML and JSON) and the runtime file in its four forms, and is refused out
// of its range by both readers under its own key; every registered shape and export format works
// by its name. A row added to a table is covered here without a new test.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "omnitune/control/runtime_file.h"
#include "omnitune/control/runtime_settings.h"
#include "omnitune/trajectory/reference.h"
#include "omnitune/tuning/controller_config.h"
#include "omnitune/tuning/export.h"
#include "testing/error_of.h"
#include "tuning/paper_fixtures.h"

namespace omnitune::tuning {
namespace {

using ::testing::HasSubstr;

ControllerConfig SchemaPaperController() { return ParseControllerConfig(omnitune::testing::kPaperControllerYaml, "paper.yaml"); }

// A value in range that differs from the default, for every setting.
double SchemaOtherValue(const control::SettingSpec& spec, const control::RuntimeSettings& defaults) {
  const double v = control::SettingValue(spec, defaults);
  switch (spec.type) {
    case control::SettingSpec::Type::kBool:
      return v != 0.0 ? 0.0 : 1.0;
    case control::SettingSpec::Type::kEnum:
      for (const auto& [name, value] : spec.spellings) {
        if (value != static_cast<int>(v)) return value;
      }
      return v;
    case control::SettingSpec::Type::kInt:
      return v + 1.0 <= spec.hi ? v + 1.0 : v - 1.0;
    case control::SettingSpec::Type::kDouble:
      return v + 0.5 * (std::min(spec.hi, v + 1.0) - v);
  }
  return v;
}

TEST(SettingsSchema, NamesAreUniqueInEveryDocument) {
  std::set<std::string> names, keys, headers;
  for (const control::SettingSpec& spec : control::RuntimeSettingSpecs()) {
    EXPECT_TRUE(names.insert(spec.name).second) << spec.name;
    EXPECT_TRUE(keys.insert(spec.runtime_key).second) << spec.runtime_key;
    EXPECT_TRUE(headers.insert(spec.header).second) << spec.header;
    EXPECT_FALSE(std::string(spec.comment).empty()) << spec.name;
    EXPECT_FALSE(control::CheckSettingValue(spec, control::SettingValue(spec, {}), {}).has_value())
        << spec.name << ": its default is out of its own range";
  }
}

TEST(SettingsSchema, EverySettingSurvivesEveryDocumentAndForm) {
  for (const control::SettingSpec& spec : control::RuntimeSettingSpecs()) {
    SCOPED_TRACE(spec.name);
    ControllerConfig c = SchemaPaperController();
    const double value = SchemaOtherValue(spec, c.settings);
    control::SetSetting(spec, c.settings, value);
    ASSERT_NE(control::SettingValue(spec, c.settings), control::SettingValue(spec, {}));
    EXPECT_EQ(control::SettingValue(spec, ParseControllerConfig(WriteControllerYaml(c), "c.yaml").settings), value);
    EXPECT_EQ(control::SettingValue(spec, ParseControllerConfig(WriteControllerJson(c), "c.json").settings), value);
    for (const ExportFormat& format : ExportFormats()) {
      SCOPED_TRACE(format.name);
      if (format.write == nullptr) continue;  // a folder of sources (firmware): tests/firmware
      control::WriteOptions w;
      const std::string text = format.write(c, w);
      control::LoadOptions load;
      if (std::string(format.name) == "header") load.format = control::RuntimeFileFormat::kHeader;
      const control::RuntimeConfig back = control::ParseRuntimeConfig(text, format.pipeline_file, load);
      EXPECT_EQ(control::SettingValue(spec, back.settings), value);
    }
  }
}

TEST(SettingsSchema, OutOfRangeIsRefusedUnderTheSettingsKeyByBothReaders) {
  for (const control::SettingSpec& spec : control::RuntimeSettingSpecs()) {
    if (spec.type != control::SettingSpec::Type::kDouble && spec.type != control::SettingSpec::Type::kInt) continue;
    SCOPED_TRACE(spec.name);
    const std::string too_big = spec.type == control::SettingSpec::Type::kInt ? "1000" : "1e301";
    const std::string doc = std::string(omnitune::testing::kPaperControllerYaml) + "runtime: {" + spec.name + ": " +
                            too_big + "}\n";
    EXPECT_THAT(omnitune::testing::ErrorOf([&] { (void)ParseControllerConfig(doc, "c.yaml"); }),
                HasSubstr(std::string("runtime.") + spec.name + ": found"));
    control::RuntimeConfig r = RuntimeConfigFrom(SchemaPaperController());
    control::SetSetting(spec, r.settings, spec.type == control::SettingSpec::Type::kInt ? 1000.0 : 1e301);
    const auto problem = r.Check();
    ASSERT_TRUE(problem.has_value());
    EXPECT_EQ(problem->key, spec.runtime_key);
  }
}

TEST(Registries, EveryShapeIsReachedByItsNameAndEndsWhereItsPathEnds) {
  const auto& shapes = trajectory::ReferenceShapes();
  ASSERT_GE(shapes.size(), 3u);
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    SCOPED_TRACE(shapes[i].name);
    const trajectory::ReferenceShape shape = trajectory::ParseReferenceShape(shapes[i].name);
    EXPECT_EQ(shape.index, static_cast<int>(i));
    EXPECT_STREQ(ToString(shape), shapes[i].name);
    for (const char* alias : shapes[i].aliases) EXPECT_EQ(trajectory::ParseReferenceShape(alias), shape);
    const auto poses = trajectory::GenerateReferenceTrajectory(shape);
    const trajectory::ShapePath path = shapes[i].path();
    ASSERT_GT(poses.size(), 10u);
    EXPECT_NEAR(poses.back().x, path.at(path.length).x, 1e-12);
    EXPECT_NEAR(poses.back().y, path.at(path.length).y, 1e-12);
  }
  EXPECT_THAT(omnitune::testing::ErrorOf([] { (void)trajectory::ParseReferenceShape("circle"); }),
              HasSubstr("expected " + trajectory::ReferenceShapeChoices()));
}

TEST(Registries, EveryExportFormatReloadsAsTheRuntimeConfiguration) {
  const ControllerConfig c = SchemaPaperController();
  const std::string expected = control::WriteRuntimeJson(RuntimeConfigFrom(c));
  std::set<std::string> names, files;
  for (const ExportFormat& format : ExportFormats()) {
    SCOPED_TRACE(format.name);
    EXPECT_TRUE(names.insert(format.name).second);
    EXPECT_TRUE(files.insert(format.pipeline_file).second);
    EXPECT_EQ(FindExportFormat(format.name), &format);
    if (format.write == nullptr) {
      // The firmware sources are no runtime file: tests/firmware compiles and runs them.
      EXPECT_NE(format.write_files, nullptr);
      EXPECT_EQ(format.write_files(c, {}).size(), 2u);
      continue;
    }
    control::LoadOptions load;
    if (std::string(format.name) == "header") load.format = control::RuntimeFileFormat::kHeader;
    const control::RuntimeConfig back = control::ParseRuntimeConfig(format.write(c, {}), format.pipeline_file, load);
    EXPECT_EQ(control::WriteRuntimeJson(back), expected);
  }
  EXPECT_EQ(FindExportFormat("yaml"), nullptr);
}

}  // namespace
}  // namespace omnitune::tuning
