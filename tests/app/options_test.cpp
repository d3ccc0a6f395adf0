#include "options.h"

#include <gtest/gtest.h>

namespace meshreel::app {
namespace {

std::variant<Options, std::string> parse(std::vector<std::string> args) {
  args.insert(args.begin(), "meshreel-studio");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return parse_options(static_cast<int>(argv.size()), argv.data());
}

TEST(Options, AutomationFlags) {
  auto r = parse({"--open", "a.obj", "--open", "b.ply", "c.glb", "--tab", "play", "--screenshot", "s.png",
                  "--frames", "5", "--size", "640x480"});
  ASSERT_TRUE(std::holds_alternative<Options>(r));
  const Options& o = std::get<Options>(r);
  EXPECT_EQ(o.open, (std::vector<std::string>{"a.obj", "b.ply", "c.glb"}));
  EXPECT_EQ(o.tab, "play");
  EXPECT_EQ(o.screenshot, "s.png");
  EXPECT_EQ(o.frames, 5);
  EXPECT_EQ(o.width, 640);
  EXPECT_EQ(o.height, 480);
}

TEST(Options, ScreenshotDefaultsToAFewFrames) {
  auto r = parse({"--screenshot", "s.png"});
  ASSERT_TRUE(std::holds_alternative<Options>(r));
  EXPECT_GT(std::get<Options>(r).frames, 0);
}

TEST(Options, CaptureSource) {
  auto r = parse({"--capture-source", "oni:face.oni", "--tab", "capture"});
  ASSERT_TRUE(std::holds_alternative<Options>(r));
  EXPECT_EQ(std::get<Options>(r).capture_source, "oni:face.oni");
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--capture-source"})));
}

TEST(Options, CaptureActions) {
  auto r = parse({"--capture-action", "record", "--capture-action", "generate", "--capture-frames", "8",
                  "--capture-record-to", "/tmp/r.oni", "--list-assets"});
  ASSERT_TRUE(std::holds_alternative<Options>(r));
  const Options& o = std::get<Options>(r);
  EXPECT_EQ(o.steps, (std::vector<AutomationStep>{{AutomationStep::Kind::Press, "capture", "record", {}},
                                                  {AutomationStep::Kind::Press, "capture", "generate", {}}}));
  EXPECT_EQ(o.capture_frames, 8);
  EXPECT_EQ(o.capture_record_to, "/tmp/r.oni");
  EXPECT_TRUE(o.list_assets);
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--capture-action", "dance"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--capture-frames", "0"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--capture-record-to"})));
}

TEST(Options, SetAndPressKeepTheirOrderAndRejectUnknownNames) {
  auto r = parse({"--set", "register.take=scans/*.ply", "--press", "register.track", "--set",
                  "compress.max_error_mm=0.5", "--press", "compress.run"});
  ASSERT_TRUE(std::holds_alternative<Options>(r)) << std::get<std::string>(r);
  const Options& o = std::get<Options>(r);
  ASSERT_EQ(o.steps.size(), 4u);
  EXPECT_EQ(o.steps[0], (AutomationStep{AutomationStep::Kind::Set, "register", "take", "scans/*.ply"}));
  EXPECT_EQ(o.steps[1], (AutomationStep{AutomationStep::Kind::Press, "register", "track", {}}));
  EXPECT_EQ(o.steps[2].value, "0.5");
  EXPECT_EQ(o.steps[3].name, "run");
  // Unknown tabs, actions and fields are usage errors that name what is known.
  auto bad_tab = parse({"--press", "kitchen.run"});
  ASSERT_TRUE(std::holds_alternative<std::string>(bad_tab));
  EXPECT_NE(std::get<std::string>(bad_tab).find("register.track"), std::string::npos);
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--press", "register.dance"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--set", "register.colour=red"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--set", "register.method"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--press"})));
}

TEST(Options, UsageErrorsAreMessages) {
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--frames", "zero"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--open"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--size", "12"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--bogus"})));
}

}  // namespace
}  // namespace meshreel::app
