// The output format rule: the extension decides, an explicit format must agree with it, a
// path without an extension takes the requested format or the fallback, and the errors name
// the parameter at fault.

#include "engine/io/output_format.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "engine/base/errors.h"

namespace countershade::testing {
namespace {

TEST(OutputFormat, NamesAndExtensionsRoundTrip) {
  for (OutputFormat f :
       {OutputFormat::vrml, OutputFormat::ply, OutputFormat::threemf, OutputFormat::obj}) {
    EXPECT_EQ(parse_output_format(output_format_name(f)), f);
    EXPECT_EQ(output_format_of("x" + std::string(output_extension(f))), f);
  }
  EXPECT_EQ(output_extension(OutputFormat::threemf), ".3mf");
  EXPECT_EQ(parse_output_format("WRL"), OutputFormat::vrml);
  EXPECT_EQ(parse_output_format("3MF"), OutputFormat::threemf);
  EXPECT_EQ(parse_output_format("stl"), std::nullopt);
  EXPECT_EQ(output_format_of("dir.v2/part.OBJ"), OutputFormat::obj);
  EXPECT_EQ(output_format_of("part"), std::nullopt);
}

std::string key_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const ParamError& e) {
    return e.key();
  }
  return "(no error)";
}

TEST(OutputFormat, TheExtensionDecidesAndAnExplicitFormatMustAgree) {
  EXPECT_EQ(resolve_output_format("a.3mf", std::nullopt), OutputFormat::threemf);
  EXPECT_EQ(resolve_output_format("a.3MF", OutputFormat::threemf), OutputFormat::threemf);
  // The fallback (a printer's preference) never overrides the extension.
  EXPECT_EQ(resolve_output_format("a.wrl", std::nullopt, OutputFormat::threemf),
            OutputFormat::vrml);
  EXPECT_EQ(key_of([] { resolve_output_format("a.wrl", OutputFormat::ply); }), "format");
  EXPECT_EQ(key_of([] { resolve_output_format("a.stl", std::nullopt); }), "output");
  EXPECT_EQ(key_of([] { resolve_output_format("a.stl", OutputFormat::ply); }), "output");
}

TEST(OutputFormat, NoExtensionTakesTheRequestedFormatThenTheFallback) {
  EXPECT_EQ(resolve_output_format("out", OutputFormat::obj), OutputFormat::obj);
  EXPECT_EQ(resolve_output_format("out", std::nullopt, OutputFormat::threemf),
            OutputFormat::threemf);
  EXPECT_EQ(resolve_output_format("out", OutputFormat::ply, OutputFormat::threemf),
            OutputFormat::ply);
  EXPECT_EQ(key_of([] { resolve_output_format("out", std::nullopt); }), "output");
}

}  // namespace
}  // namespace countershade::testing
