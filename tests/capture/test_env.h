// What the capture suite's main() sets up before OpenNI2 starts: a temporary folder with a sphere in front
// of a wall (OBJ) and the virtual sensor spec that renders it, named by MESHREEL_VIRTUAL_SENSOR.
#pragma once

#include <string>

namespace meshreel::capture::test {

const std::string& temp_dir();
const std::string& sensor_spec_path();

}  // namespace meshreel::capture::test
