#include "meshreel/capture/openni_devices.h"

#include <gtest/gtest.h>

#include <chrono>

// The real OpenNI2 library, no sensor attached (as on CI): discovery must answer quickly with an empty list
// or real devices, never hang.
TEST(OpenNIDevices, EnumerationAnswersQuickly) {
  const auto t0 = std::chrono::steady_clock::now();
  auto devices = meshreel::capture::list_openni_devices();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(devices.ok()) << devices.error().message;
  for (const auto& d : *devices) EXPECT_FALSE(d.uri.empty());
  EXPECT_LT(secs, 5.0);
  EXPECT_EQ(meshreel::capture::openni_version().rfind("OpenNI 2.", 0), 0u) << meshreel::capture::openni_version();
}
