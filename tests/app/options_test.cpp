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
  EXPECT_EQ(o.capture_actions, (std::vector<std::string>{"record", "generate"}));
  EXPECT_EQ(o.capture_frames, 8);
  EXPECT_EQ(o.capture_record_to, "/tmp/r.oni");
  EXPECT_TRUE(o.list_assets);
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--capture-action", "dance"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--capture-frames", "0"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--capture-record-to"})));
}

TEST(Options, UsageErrorsAreMessages) {
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--frames", "zero"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--open"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--size", "12"})));
  EXPECT_TRUE(std::holds_alternative<std::string>(parse({"--bogus"})));
}

}  // namespace
}  // namespace meshreel::app
