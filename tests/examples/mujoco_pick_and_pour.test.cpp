// The pick-and-pour example's MuJoCo backend (examples/pick_and_pour/mujoco_*.hpp): the scene loads from
// the YuMi's URDF, rlfd's capsules contain the robot's meshes, bad scene files are refused with one line
// naming the file, and one seeded trial of the paper's controller grasps the can, carries it and pours
// the water into the bucket by MuJoCo's physics.
#include "controller_policy.hpp"
#include "demonstrator.hpp"
#include "mujoco_plant.hpp"
#include "mujoco_simulation.hpp"
#include "pipeline.hpp"
#include "scenarios.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace pp = pick_and_pour;
namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A copy of the project's YuMi folder in a fresh directory, its URDF text passed through `edit`.
template <typename Edit>
fs::path edited_copy(const std::string& name, Edit edit) {
  const fs::path source = fs::path(pp::default_yumi_urdf()).parent_path();
  const fs::path dir = fs::temp_directory_path() / ("rlfd_mujoco_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy(source / "meshes", dir / "meshes");
  std::ofstream(dir / "yumi_mujoco.urdf") << edit(read(source / "yumi_mujoco.urdf"));
  return dir / "yumi_mujoco.urdf";
}

/// The message of the std::runtime_error that `fn` throws ("" when it does not throw).
template <typename Fn>
std::string error_of(Fn fn) {
  try {
    fn();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

pp::TrialSetup generalisation_trial(const pp::Chain& chain, const pp::Scene& scene, const pp::DemoEvents& events,
                                    double duration, int index) {
  pp::ScenarioSettings settings;
  return pp::make_trial(pp::ScenarioKind::generalisation, index, 1, chain, scene, events, duration, settings,
                        [](const pp::TrialSetup&) { return pp::NominalRun{}; });
}

}  // namespace

// The capsules of rlfd/robot/yumi.hpp are the cylinders fitted to these meshes, their radii rounded up to
// 0.1 mm: every vertex must be inside (links 1 and 2 were 0.006 and 0.020 mm outside before the rounding up).

TEST_CASE("the YuMi's meshes lie inside rlfd's link capsules to the capsules' last digit", "[mujoco]") {
  const pp::Chain chain;
  const pp::Scene scene;
  pp::MujocoPlant plant(pp::default_yumi_urdf());
  pp::DemoEvents events;
  events.pour_start = 5;
  const pp::TrialSetup trial = generalisation_trial(chain, scene, events, 8.0, 0);
  // Two configurations: the meshes are rigid in their links, so each must give the same verdict.
  for (const pp::JointVector& q :
       {pp::home_configuration(chain, scene), pp::JointVector(pp::JointVector::Constant(0.3))}) {
    plant.reset(scene, trial, q, 0.0);
    const auto protrusions = plant.capsule_protrusions();
    REQUIRE(protrusions.size() == 10);  // links 1–7, the gripper's base and two fingers
    for (const auto& p : protrusions) {
      INFO(p.geom << " protrudes " << p.protrusion << " m from capsule " << p.capsule);
      CHECK(p.protrusion <= 0.0);
    }
  }
}

TEST_CASE("bad scene files are refused with one line naming the file", "[mujoco]") {
  const fs::path missing_mesh = edited_copy("missing_mesh", [](std::string s) { return s; });
  fs::remove(missing_mesh.parent_path() / "meshes" / "link_4.stl");
  const std::string a = error_of([&] { pp::MujocoPlant plant(missing_mesh.string()); });
  CHECK(a.find((missing_mesh.parent_path() / "meshes" / "link_4.stl").string()) != std::string::npos);
  CHECK(a.find('\n') == std::string::npos);

  const fs::path malformed = edited_copy("malformed", [](std::string s) { return s.substr(0, s.size() / 2); });
  const std::string b = error_of([&] { pp::MujocoPlant plant(malformed.string()); });
  CHECK(b.rfind(malformed.string() + ": ", 0) == 0);
  CHECK(b.find('\n') == std::string::npos);

  const std::string c = error_of([] { pp::MujocoPlant plant("/nonexistent/yumi.urdf"); });
  CHECK(c == "/nonexistent/yumi.urdf: cannot open");
}

TEST_CASE("one seeded trial grasps the can, carries it and pours the water into the bucket", "[mujoco]") {
  const pp::Chain chain;
  const pp::Scene scene;
  const pp::PlacementRange range;
  pp::Rng rng(1);
  int rejected = 0;
  const auto demos = pp::make_demonstrations(chain, scene, 6, rng, range, pp::DemoSettings{}, rejected);
  pp::PipelineSettings learn;
  learn.k_max = 10;
  const pp::LearnedTask task = pp::learn_task(scene, demos, learn);
  const pp::TrialSetup trial = generalisation_trial(chain, scene, task.events, task.duration, 0);

  pp::MujocoPlant plant(pp::default_yumi_urdf());
  pp::ControllerPolicy policy(task.model, scene, rlfd::ControlPolicy::kPaper);
  pp::SimSettings sim;
  const pp::MujocoTiming timing{task.events.grasp, task.events.pour_start, task.events.pour_back};
  long cycles = 0;
  int most_in_can = 0;
  const pp::MujocoTrialResult r =
      pp::run_mujoco_trial(trial, policy, chain, scene, pp::home_configuration(chain, scene), timing, sim,
                           pp::PhysicalTolerances{}, plant, [&](const pp::MujocoCycleRecord& c) {
                             ++cycles;
                             most_in_can = std::max(most_in_can, c.physics.in_can);
                           });
  CHECK(cycles > 1000);
  CHECK(most_in_can == plant.water_count());  // the water started in the can
  CHECK(r.kinematic.outcome.grasp_ok);
  CHECK(r.physics.grasped);
  CHECK(r.physics.held);
  CHECK(r.physics.spilled <= 0.05);
  CHECK(r.physics.in_bucket >= 0.9);
  CHECK(r.physics.contact_free);
  CHECK(r.physics.success());
}
