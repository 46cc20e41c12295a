// Scene files: a valid scene gives the right engine structs; each broken scene is refused with a
// one-line InputError naming the file, the key and the line; --set overrides edit the tree.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "support/scenes.hpp"
#include "core/timestep.hpp"
#include "io/scene.hpp"
#include "io/yaml_reader.hpp"

namespace fs = std::filesystem;

namespace {

// Line numbers in the comments are the ones the broken cases below refer to.
const std::string valid_scene = "materials:\n" + pbtest::paper_powder_entry + R"(  plate:
    density: 7800
    youngs_modulus: 2.0e11
    poisson_ratio: 0.28
    restitution: 0.5
    sliding_friction: 0.4
    rolling_friction: 0.1
    cohesion_energy_density: 0
    rigid: true
domain:
  min: [0, 0, 0]
  max: [1.0e-3, 1.0e-3, 1.0e-3]
  periodic: [true, false, false]
gravity: [0, 0, -9.81]
timestep_rayleigh_fraction: 0.1
duration: 1.0e-4
walls:
  - type: plane
    point: [0, 0, 0]
    normal: [0, 0, 2]
  - type: disk
    name: plate
    material: plate
    center: [5.0e-4, 5.0e-4, 0]
    normal: [1, 1, 0]
    radius: 2.0e-4
    velocity: [0, 0, 0.01]
    move_start_s: 1.0e-5
particles:
  - diameter: 2.0e-5
    position: [5.0e-4, 5.0e-4, 5.0e-4]
    material: powder
    velocity: [0, 0, -0.1]
insert:
  - count: 10
    region: {min: [0, 0, 1.0e-4], max: [1.0e-3, 1.0e-3, 5.0e-4]}
    diameters: [2.0e-5, 3.0e-5]
    number_fractions: [0.5, 0.5]
    seed: 7
    material: powder
)";

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("pb_test_scene_" + std::to_string(getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    std::ofstream(p) << text;
    return p.string();
  }

 private:
  fs::path path_;
};

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The valid scene with line `line` (1-based) replaced by `replacement` (nullopt: deleted).
std::string edited(int line, const std::optional<std::string>& replacement) {
  std::string out;
  const auto lines = lines_of(valid_scene);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (static_cast<int>(k) + 1 != line)
      out += lines[k] + "\n";
    else if (replacement)
      out += *replacement + "\n";
  }
  return out;
}

pb::io::InputError expect_input_error(const std::string& path,
                                      const std::vector<std::string>& overrides = {}) {
  try {
    pb::io::load_scene(path, overrides);
  } catch (const pb::io::InputError& e) {
    return e;
  }
  ADD_FAILURE() << path << ": no InputError";
  return pb::io::InputError(pb::io::Location{}, "");
}

TEST(scene_file, ValidSceneGivesTheEngineStructs) {
  TempDir dir;
  const pb::io::SceneConfig s = pb::io::load_scene(dir.write("valid.yaml", valid_scene));
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.material_names[0], "powder");
  EXPECT_EQ(s.material_names[1], "plate");
  EXPECT_DOUBLE_EQ(s.materials[0].density, 9187.0);
  EXPECT_DOUBLE_EQ(s.materials[0].youngs_modulus, 2.0e8);
  EXPECT_DOUBLE_EQ(s.materials[0].cohesion_energy_density, 9.0e4);
  EXPECT_EQ(s.materials[0].cohesion_model, pb::CohesionModel::sjkr);
  EXPECT_FALSE(s.materials[0].rigid);
  EXPECT_TRUE(s.materials[1].rigid);

  EXPECT_TRUE(s.settings.domain.periodic[0]);
  EXPECT_FALSE(s.settings.domain.periodic[2]);
  EXPECT_DOUBLE_EQ(s.settings.domain.max.x(), 1.0e-3);
  EXPECT_DOUBLE_EQ(s.settings.gravity.initial.z(), -9.81);
  EXPECT_DOUBLE_EQ(s.duration, 1.0e-4);

  ASSERT_EQ(s.walls.size(), 2u);
  EXPECT_EQ(s.walls[0].shape, pb::WallShape::plane);
  EXPECT_EQ(s.walls[0].name, "walls[0]");
  EXPECT_EQ(s.walls[0].material, 0);  // default: the first non-rigid material
  EXPECT_NEAR((s.walls[0].normal - pb::Vec3(0, 0, 1)).norm(), 0.0, 1e-15);
  EXPECT_EQ(s.walls[1].shape, pb::WallShape::disk);
  EXPECT_EQ(s.walls[1].name, "plate");
  EXPECT_EQ(s.walls[1].material, 1);
  EXPECT_NEAR((s.walls[1].normal - pb::Vec3(1, 1, 0) / std::sqrt(2.0)).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(s.walls[1].radius, 2.0e-4);
  EXPECT_DOUBLE_EQ(s.walls[1].motion.velocity.z(), 0.01);
  EXPECT_DOUBLE_EQ(s.walls[1].motion.start_time, 1.0e-5);
  EXPECT_TRUE(std::isinf(s.walls[1].motion.stop_time));

  ASSERT_EQ(s.particles.size(), 1u);
  EXPECT_DOUBLE_EQ(s.particles[0].diameter, 2.0e-5);
  EXPECT_DOUBLE_EQ(s.particles[0].velocity.z(), -0.1);
  EXPECT_EQ(s.particles[0].material, 0);

  ASSERT_EQ(s.insertions.size(), 1u);
  EXPECT_EQ(s.insertions[0].count, 10u);
  EXPECT_EQ(s.insertions[0].seed, 7u);
  EXPECT_DOUBLE_EQ(s.insertions[0].region_min.z(), 1.0e-4);
  EXPECT_DOUBLE_EQ(s.insertions[0].region_max.z(), 5.0e-4);
  EXPECT_EQ(s.insertions[0].diameters.size(), 2u);
  EXPECT_EQ(s.insertion_sources[0].line, 44);

  // Smallest particle: 20 um; dt = 0.1 of its Rayleigh time.
  const double t_r = pb::rayleigh_time(1.0e-5, s.materials[0]);
  EXPECT_NEAR(s.timestep.rayleigh_time, t_r, 1e-20);
  EXPECT_NEAR(s.settings.timestep, 0.1 * t_r, 1e-22);
  EXPECT_TRUE(s.timestep.warning.empty());
  EXPECT_EQ(s.step_count(), static_cast<std::int64_t>(std::ceil(1.0e-4 / (0.1 * t_r))));
  EXPECT_EQ(s.cohesion_models(), std::vector<std::string>{"sjkr"});
}

TEST(scene_file, BuildsASimulationWithAllParticles) {
  TempDir dir;
  const auto s = pb::io::load_scene(dir.write("valid.yaml", valid_scene));
  const auto sim = pb::io::build_simulation(s);
  EXPECT_EQ(sim->particles().size(), 11u);
  EXPECT_EQ(sim->walls().size(), 2u);
}

TEST(scene_file, GivenTimestepAndTiltedGravity) {
  TempDir dir;
  std::string text = edited(24, "timestep: 4.0e-8");
  text = text.replace(text.find("gravity: [0, 0, -9.81]"), 22,
                      "gravity: {vector: [0, 0, -9.81], tilt: {axis: [0, 2, 0], rate_deg_per_s: 90, "
                      "start_s: 1.0e-5, max_deg: 45}}");
  const auto s = pb::io::load_scene(dir.write("tilt.yaml", text));
  EXPECT_DOUBLE_EQ(s.settings.timestep, 4.0e-8);
  EXPECT_NEAR((s.settings.gravity.tilt_axis - pb::Vec3::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_NEAR(s.settings.gravity.tilt_rate, M_PI / 2.0, 1e-12);
  EXPECT_NEAR(s.settings.gravity.tilt_max, M_PI / 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.settings.gravity.tilt_start, 1.0e-5);
}

TEST(scene_file, PaperTimestepWarns) {
  TempDir dir;
  std::string text = edited(24, "timestep: 4.0e-8");
  text.replace(text.find("[2.0e-5, 3.0e-5]"), 16, "[1.3e-5, 3.0e-5]");
  const auto s = pb::io::load_scene(dir.write("paper_dt.yaml", text));
  EXPECT_NEAR(s.timestep.fraction, 0.166, 0.001);
  EXPECT_NE(s.timestep.warning.find("Rayleigh"), std::string::npos);
}

TEST(scene_file, DefaultWallMaterialIsTheFirstNonRigidOne) {
  TempDir dir;
  const std::string text = R"(materials:
  steel: {density: 7800, youngs_modulus: 2e11, poisson_ratio: 0.3, restitution: 0.5,
          sliding_friction: 0.5, rolling_friction: 0, cohesion_energy_density: 0, rigid: true}
  powder: {density: 9187, youngs_modulus: 2e8, poisson_ratio: 0.3, restitution: 0.7,
           sliding_friction: 0.7, rolling_friction: 0.15, cohesion_energy_density: 9e4}
domain: {min: [0, 0, 0], max: [1e-3, 1e-3, 1e-3]}
timestep: 1e-8
duration: 1e-5
walls: [{type: cylinder, point: [5e-4, 5e-4, 0], axis: [0, 0, 3], radius: 4e-4}]
particles: [{diameter: 2e-5, position: [5e-4, 5e-4, 5e-4], material: powder}]
)";
  const auto s = pb::io::load_scene(dir.write("order.yaml", text));
  EXPECT_EQ(s.walls[0].material, 1);
  EXPECT_EQ(s.walls[0].shape, pb::WallShape::cylinder);
  EXPECT_DOUBLE_EQ(s.walls[0].length, 0.0);
  EXPECT_NEAR((s.walls[0].normal - pb::Vec3::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_FALSE(s.settings.domain.periodic[0]);
}

struct BrokenCase {
  const char* what;
  int line;                                // edited line of valid_scene
  std::optional<std::string> replacement;  // nullopt: the line is deleted
  const char* key;
  int expected_line;
};

const BrokenCase broken_cases[] = {
    {"poisson 0.5", 5, "    poisson_ratio: 0.5", "materials.powder.poisson_ratio", 5},
    {"negative poisson", 5, "    poisson_ratio: -0.1", "materials.powder.poisson_ratio", 5},
    {"negative density", 3, "    density: -1", "materials.powder.density", 3},
    {"zero E", 4, "    youngs_modulus: 0", "materials.powder.youngs_modulus", 4},
    {"E not a number", 4, "    youngs_modulus: soft", "materials.powder.youngs_modulus", 4},
    {"restitution 0", 6, "    restitution: 0", "materials.powder.restitution", 6},
    {"restitution > 1", 6, "    restitution: 1.5", "materials.powder.restitution", 6},
    {"negative friction", 7, "    sliding_friction: -0.1", "materials.powder.sliding_friction", 7},
    {"negative rolling", 8, "    rolling_friction: -1", "materials.powder.rolling_friction", 8},
    {"negative cohesion", 9, "    cohesion_energy_density: -5", "materials.powder.cohesion_energy_density", 9},
    {"unknown material key", 3, "    densty: 9187", "materials.powder.densty", 3},
    {"missing density", 3, std::nullopt, "materials.powder.density", 2},
    {"bad cohesion model", 9, "    cohesion_energy_density: 9.0e4\n    cohesion_model: jkr",
     "materials.powder.cohesion_model", 10},
    {"mixed cohesion models", 18, "    rigid: true\n    cohesion_model: sjkr2",
     "materials.plate.cohesion_model", 19},
    {"rigid not a bool", 18, "    rigid: maybe", "materials.plate.rigid", 18},
    {"domain min >= max", 21, "  max: [1.0e-3, 0, 1.0e-3]", "domain.max", 21},
    {"domain vector of 2", 21, "  max: [1.0e-3, 1.0e-3]", "domain.max", 21},
    {"periodic of 2", 22, "  periodic: [true, false]", "domain.periodic", 22},
    {"periodic not bools", 22, "  periodic: [true, 2, false]", "domain.periodic", 22},
    {"periodic too short", 21, "  max: [5.0e-5, 1.0e-3, 1.0e-3]", "domain.periodic", 22},
    {"unknown top-level key", 23, "gravty: [0, 0, -9.81]", "gravty", 23},
    {"both timesteps", 24, "timestep_rayleigh_fraction: 0.1\ntimestep: 1.0e-8",
     "timestep_rayleigh_fraction", 24},
    {"no timestep", 24, std::nullopt, "timestep", 1},
    {"unstable timestep", 24, "timestep: 1.0e-6", "timestep", 24},
    {"zero duration", 25, "duration: 0", "duration", 25},
    {"missing duration", 25, std::nullopt, "duration", 1},
    {"unknown wall type", 27, "  - type: sphere", "walls[0].type", 27},
    {"zero normal", 29, "    normal: [0, 0, 0]", "walls[0].normal", 29},
    {"missing plane point", 28, std::nullopt, "walls[0].point", 27},
    {"key of another shape", 35, "    length: 2.0e-4", "walls[1].length", 35},
    {"unknown wall material", 32, "    material: steel", "walls[1].material", 32},
    {"negative disk radius", 35, "    radius: -2.0e-4", "walls[1].radius", 35},
    {"stop before start", 37, "    move_start_s: 1.0e-5\n    move_stop_s: 1.0e-6",
     "walls[1].move_stop_s", 38},
    {"negative diameter", 39, "  - diameter: -2.0e-5", "particles[0].diameter", 39},
    {"zero diameter", 39, "  - diameter: 0", "particles[0].diameter", 39},
    {"rigid particle", 41, "    material: plate", "particles[0].material", 41},
    {"unknown particle material", 41, "    material: steel", "particles[0].material", 41},
    {"particle outside domain", 40, "    position: [5.0e-4, 5.0e-4, 2.0e-3]", "particles[0].position", 40},
    {"velocity not a vector", 42, "    velocity: fast", "particles[0].velocity", 42},
    {"overlapping particles", 42,
     "    velocity: [0, 0, -0.1]\n  - diameter: 2.0e-5\n    position: [5.05e-4, 5.0e-4, 5.0e-4]\n    material: powder",
     "particles[1].position", 44},
    {"overlapping across the periodic x boundary", 40,
     "    position: [1.0e-6, 5.0e-4, 5.0e-4]\n    material: powder\n  - diameter: 2.0e-5\n"
     "    position: [9.99e-4, 5.0e-4, 5.0e-4]",
     "particles[1].position", 43},
    {"count 0", 44, "  - count: 0", "insert[0].count", 44},
    {"count not integer", 44, "  - count: 2.5", "insert[0].count", 44},
    {"region min >= max", 45, "    region: {min: [0, 0, 1.0e-4], max: [1.0e-3, 1.0e-3, 1.0e-4]}",
     "insert[0].region.max", 45},
    {"negative insert diameter", 46, "    diameters: [2.0e-5, -3.0e-5]", "insert[0].diameters[1]", 46},
    {"fractions do not sum to 1", 47, "    number_fractions: [0.5, 0.4]", "insert[0].number_fractions", 47},
    {"fractions of another length", 47, "    number_fractions: [0.2, 0.3, 0.5]",
     "insert[0].number_fractions", 47},
    {"negative seed", 48, "    seed: -7", "insert[0].seed", 48},
    {"rigid insert", 49, "    material: plate", "insert[0].material", 49},
};

TEST(scene_file, BrokenInputsNameFileKeyAndLine) {
  TempDir dir;
  int n = 0;
  for (const BrokenCase& c : broken_cases) {
    SCOPED_TRACE(c.what);
    const std::string path = dir.write("broken_" + std::to_string(n++) + ".yaml",
                                       edited(c.line, c.replacement));
    const pb::io::InputError e = expect_input_error(path);
    const std::string prefix = path + ":" + std::to_string(c.expected_line) + ": " + c.key + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what() << "\n  expected prefix " << prefix;
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    EXPECT_EQ(e.line(), c.expected_line);
    EXPECT_EQ(e.key(), c.key);
    EXPECT_EQ(e.file(), path);
  }
}

TEST(scene_file, ParticlesOverlappingLessThanTheEngineAllowsAreAccepted) {
  TempDir dir;
  // Two 20 um particles 19 um apart: an overlap of 1 um, 10 % of the radius (the limit is 30 %).
  const std::string path = dir.write("touching.yaml", edited(42, std::string("    velocity: [0, 0, -0.1]\n"
                                                                "  - diameter: 2.0e-5\n"
                                                                "    position: [5.19e-4, 5.0e-4, 5.0e-4]\n"
                                                                "    material: powder")));
  EXPECT_EQ(pb::io::load_scene(path).particles.size(), 2u);
}

TEST(scene_file, ADomainSmallerThanAParticleIsRefused) {
  TempDir dir;
  const std::string text = R"(materials:
  powder: {density: 9187, youngs_modulus: 2e8, poisson_ratio: 0.3, restitution: 0.7,
           sliding_friction: 0.7, rolling_friction: 0.15, cohesion_energy_density: 9e4}
domain: {min: [0, 0, 0], max: [1.0e-3, 1.0e-3, 1.5e-5]}
timestep: 1e-8
duration: 1e-5
particles: [{diameter: 2.0e-5, position: [5e-4, 5e-4, 7.5e-6], material: powder}]
)";
  const pb::io::InputError e = expect_input_error(dir.write("flat.yaml", text));
  EXPECT_EQ(e.key(), "domain.max");
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(std::string(e.what()).find("axis z"), std::string::npos) << e.what();
}

TEST(scene_file, MessageHasExpectedAndGot) {
  TempDir dir;
  const std::string path = dir.write("nu.yaml", edited(5, "    poisson_ratio: 0.5"));
  const auto e = expect_input_error(path);
  EXPECT_EQ(std::string(e.what()), path + ":5: materials.powder.poisson_ratio: expected a number in [0, 0.5), got 0.5");
}

TEST(scene_file, UnreadableAndSyntacticallyBrokenFiles) {
  TempDir dir;
  const auto missing = expect_input_error("/nonexistent/scene.yaml");
  EXPECT_NE(std::string(missing.what()).find("/nonexistent/scene.yaml"), std::string::npos);
  const std::string path = dir.write("syntax.yaml", edited(21, "  max: [1.0e-3, 1.0e-3"));
  const auto e = expect_input_error(path);
  EXPECT_EQ(std::string(e.what()).rfind(path + ":", 0), 0u) << e.what();
  EXPECT_NE(std::string(e.what()).find("YAML syntax error"), std::string::npos);
  EXPECT_GT(e.line(), 0);
  const auto empty = expect_input_error(dir.write("empty.yaml", ""));
  EXPECT_NE(std::string(empty.what()).find("expected a map"), std::string::npos);
}

// Too many particles for the region (1e-3 x 1e-3 x 4e-4 m of 20 and 30 um spheres: 32,330 at the
// densest packing, and random insertion jams near a third of the volume): more than the densest
// packing holds is refused as the file is read, naming the count; fewer that random insertion
// still cannot place fail when the scene is built, on the same entry.
TEST(scene_file, InsertionTooFullIsAnInputErrorOnItsEntry) {
  TempDir dir;
  const std::string beyond = dir.write("beyond.yaml", edited(44, "  - count: 100000"));
  try {
    pb::io::load_scene(beyond);
    FAIL() << "no InputError";
  } catch (const pb::io::InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(beyond + ":44: insert[0].count: expected at most ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("densest packing"), std::string::npos) << e.what();
  }
  const std::string full = dir.write("full.yaml", edited(44, "  - count: 25000"));
  const auto s = pb::io::load_scene(full);
  try {
    pb::io::build_simulation(s);
    FAIL() << "no InputError";
  } catch (const pb::io::InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(full + ":44: insert[0]: ", 0), 0u) << e.what();
  }
}

// ---------------------------------------------------------------- --set overrides

TEST(scene_overrides, ReplaceValuesBeforeValidation) {
  TempDir dir;
  const std::string path = dir.write("valid.yaml", valid_scene);
  const auto s = pb::io::load_scene(
      path, {"duration=2e-4", "walls[1].radius=3e-4", "walls.0.normal=[0, 0, -1]", "gravity=[0,0,-1]",
             "materials.powder.cohesion_model=sjkr2", "materials.plate.cohesion_model=sjkr2",
             "insert[0].number_fractions=[0.25, 0.75]"});
  EXPECT_DOUBLE_EQ(s.duration, 2e-4);
  EXPECT_DOUBLE_EQ(s.walls[1].radius, 3e-4);
  EXPECT_NEAR((s.walls[0].normal + pb::Vec3::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(s.settings.gravity.initial.z(), -1.0);
  EXPECT_EQ(s.materials[0].cohesion_model, pb::CohesionModel::sjkr2);
  EXPECT_EQ(s.cohesion_models(), std::vector<std::string>{"sjkr2"});
  EXPECT_DOUBLE_EQ(s.insertions[0].number_fractions[1], 0.75);

  // The resolved config reproduces the overridden scene.
  const auto again = pb::io::load_scene(dir.write("resolved.yaml", s.resolved_yaml));
  EXPECT_DOUBLE_EQ(again.duration, 2e-4);
  EXPECT_DOUBLE_EQ(again.walls[1].radius, 3e-4);
  EXPECT_EQ(again.materials[1].cohesion_model, pb::CohesionModel::sjkr2);
}

TEST(scene_overrides, UnknownPathsAndBadValuesAreInputErrors) {
  TempDir dir;
  const std::string path = dir.write("valid.yaml", valid_scene);
  const auto expect_key = [&](const std::string& assignment, const std::string& key) {
    SCOPED_TRACE(assignment);
    const auto e = expect_input_error(path, {assignment});
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.key(), key);
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  };
  expect_key("materials.steel.density=1", "materials.steel");   // parent map absent
  expect_key("nothere.x=1", "nothere");
  expect_key("walls[5].radius=1", "walls[5]");
  expect_key("duration.x=1", "duration");                      // a scalar has no keys
  expect_key("materials.powder.densty=1", "materials.powder.densty");  // created, then unknown
  expect_key("materials.powder.poisson_ratio=0.7", "materials.powder.poisson_ratio");
  expect_key("duration=", "duration");
  const auto e = expect_input_error(path, {"materials.powder.poisson_ratio=0.7"});
  EXPECT_EQ(std::string(e.what()),
            path + ": materials.powder.poisson_ratio (from --set): expected a number in [0, 0.5), got 0.7");
  const auto no_equals = expect_input_error(path, {"duration"});
  EXPECT_NE(std::string(no_equals.what()).find("KEY=VALUE"), std::string::npos);
}

TEST(scene_overrides, ApplyOverrideEditsATree) {
  YAML::Node root = YAML::Load("a: {b: {c: 1}}\nlist: [{x: 1}, {x: 2}]\n");
  EXPECT_EQ(pb::io::apply_override(root, "a.b.c=2"), "a.b.c");
  EXPECT_EQ(root["a"]["b"]["c"].as<int>(), 2);
  EXPECT_EQ(pb::io::apply_override(root, "a.b.d=[1, 2, 3]"), "a.b.d");
  EXPECT_EQ(root["a"]["b"]["d"].size(), 3u);
  EXPECT_EQ(pb::io::apply_override(root, "list.1.x=5"), "list[1].x");
  EXPECT_EQ(root["list"][1]["x"].as<int>(), 5);
  EXPECT_EQ(pb::io::apply_override(root, "list[0]={x: 7, y: 8}"), "list[0]");
  EXPECT_EQ(root["list"][0]["y"].as<int>(), 8);
  EXPECT_EQ(root["list"].size(), 2u);
  EXPECT_THROW(pb::io::apply_override(root, "a.z.c=1"), pb::io::InputError);
  EXPECT_THROW(pb::io::apply_override(root, "list[2].x=1"), pb::io::InputError);
  EXPECT_THROW(pb::io::apply_override(root, "a..b=1"), pb::io::InputError);
  EXPECT_THROW(pb::io::apply_override(root, "a.b.c=[1, 2"), pb::io::InputError);
}

}  // namespace
