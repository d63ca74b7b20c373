// `mcverify robot` and `mcverify templates` end to end.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/io.h"
#include "tests/cli/cli_runner.h"

namespace {

using mcv::Json;
using mcv::cli_test::CliRun;
using mcv::cli_test::run;

TEST(CliRobot, Gen3HomePoseAsInTheFactsFile) {
  const CliRun r = run("robot kinova_gen3 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const Json j = Json::parse(r.out);
  ASSERT_EQ(j["joints"].size(), 7u);
  EXPECT_EQ(j["joints"][0]["name"], "Actuator1");
  // [roll, pitch, yaw, x, y, z] of end_effector_link at home (../shared/data/robots-and-scenes.md), 1e-3.
  const double expected[6] = {1.57108, 0.0, 1.57079, 0.45660, 0.00135, 0.43363};
  ASSERT_EQ(j["ee_pose"].size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(j["ee_pose"][i].get<double>(), expected[i], 1e-3) << i;
}

TEST(CliRobot, UnknownRobotAndWrongCountExit2) {
  CliRun r = run("robot ur5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("kinova_gen3"), std::string::npos) << r.err;
  r = run("robot franka_panda --q 0,0,0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("7"), std::string::npos) << r.err;
}

TEST(CliTemplates, YamlCatalogueListsTheRegistry) {
  const CliRun r = run("templates --yaml");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* name : {"LQRController", "PoseForceController", "setup_linear_model"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
}

}  // namespace
