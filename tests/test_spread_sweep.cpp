// The sweep of any key of a spreading study (sweep.keys, sweep.variants): the points and their
// configs, case names, case and fill keys, refused sweeps reported at their line, aggregation by
// point; the feedstock readings (pocket or heap, fill height) and the surface level.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>
#include <string>

#include "io/input_error.hpp"
#include "io/json_writer.hpp"
#include "io/yaml_reader.hpp"
#include "studies/bed_analysis.hpp"
#include "studies/spread_config.hpp"
#include "studies/spread_study.hpp"
#include "support/spread_micro.hpp"

using nlohmann::json;
using namespace pb::studies;

namespace {

const std::string micro = pbtest::micro_spread_study;
const std::string base_sweep = "sweep: {blade_speeds_m_s: [1.0], layer_gaps_m: [80.0e-6], seeds: 1}\n";

// The micro study with its sweep replaced by `sweep` (a block of YAML).
std::string with_sweep(const std::string& sweep) {
  std::string text = micro;
  const auto at = text.find(base_sweep);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, base_sweep.size(), sweep);
  return text;
}

SpreadConfig parse(const std::string& text) {
  const pb::io::YamlDocument doc = pb::io::parse_yaml_text(text, "micro.yaml");
  return parse_spread_config(doc);
}

pb::io::InputError error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const pb::io::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return pb::io::InputError({}, "");
}

// The 1-based line of `needle` in `text`.
int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

}  // namespace

TEST(SpreadSweep, NoSweptKeysIsOnePointWithTheStudysOwnNames) {
  const SpreadConfig c = parse(micro);
  ASSERT_EQ(c.points.size(), 1u);
  EXPECT_EQ(c.points[0].label, "");
  ASSERT_EQ(c.cases().size(), 1u);
  EXPECT_EQ(c.cases()[0].name, "speed1000mm_s-gap80um-seed1");
  EXPECT_EQ(&c.config_for(c.cases()[0]), &c);
}

TEST(SpreadSweep, KeysSweepEveryCombinationAndEachPointReadsItsValues) {
  const SpreadConfig c = parse(with_sweep(R"(sweep:
  blade_speeds_m_s: [1.0, 2.0]
  layer_gaps_m: [80.0e-6]
  seeds: 2
  keys:
    geometry.blade_clearance: [21.0e-6, 28.0e-6]
    materials.powder.sliding_friction: [0.5, 0.7, 0.9]
)"));
  ASSERT_EQ(c.points.size(), 6u);
  EXPECT_EQ(c.cases().size(), 6u * 2u * 2u);
  // The last key runs fastest; labels name the key's last part and its value.
  EXPECT_EQ(c.points[0].label, "blade_clearance2p1e-05-sliding_friction0p5");
  EXPECT_EQ(c.points[5].label, "blade_clearance2p8e-05-sliding_friction0p9");
  for (std::size_t p = 0; p < c.points.size(); ++p) {
    ASSERT_TRUE(c.points[p].config);
    EXPECT_DOUBLE_EQ(c.points[p].config->geometry.blade_clearance, p < 3 ? 21e-6 : 28e-6);
    EXPECT_DOUBLE_EQ(c.points[p].config->powder.sliding_friction, 0.5 + 0.2 * static_cast<double>(p % 3));
    EXPECT_EQ(c.points[p].keys, (std::vector<std::string>{"geometry.blade_clearance",
                                                          "materials.powder.sliding_friction"}));
  }
  // Every case has its own name and its own key; a case runs with its point's config.
  const std::vector<SpreadCase> cases = c.cases();
  for (std::size_t a = 0; a < cases.size(); ++a) {
    EXPECT_DOUBLE_EQ(c.geometry_for(cases[a]).blade_clearance, c.points[cases[a].point].config->geometry.blade_clearance);
    for (std::size_t b = a + 1; b < cases.size(); ++b) {
      EXPECT_NE(cases[a].name, cases[b].name);
      EXPECT_NE(case_key(c, cases[a]), case_key(c, cases[b]));
    }
  }
  EXPECT_EQ(cases[0].name, "blade_clearance2p1e-05-sliding_friction0p5-speed1000mm_s-gap80um-seed1");
  const json swept = swept_json(c.points[4]);
  EXPECT_DOUBLE_EQ(swept["geometry.blade_clearance"].get<double>(), 28e-6);
  EXPECT_DOUBLE_EQ(swept["materials.powder.sliding_friction"].get<double>(), 0.7);
}

TEST(SpreadSweep, AVariantWithoutSettingsIsTheStudyFileAndKeepsItsResults) {
  const SpreadConfig plain = parse(micro);
  const SpreadConfig c = parse(with_sweep(R"(sweep:
  blade_speeds_m_s: [1.0]
  layer_gaps_m: [80.0e-6]
  seeds: 1
  variants:
    - name: pocket
    - name: heaped
      set: {geometry.reservoir: heap, fill.particles: 40}
)"));
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.points[1].variant, "heaped");
  EXPECT_EQ(c.points[1].config->geometry.reservoir, FeedstockReading::heap);
  EXPECT_EQ(c.points[1].config->particles, 40u);
  EXPECT_EQ(c.points[0].config->geometry.reservoir, FeedstockReading::pocket);
  // The settings-free variant's cases have the study file's key: finished results stay valid
  // when variants are added around them.
  EXPECT_EQ(case_key(c, c.cases()[0]), case_key(plain, plain.cases()[0]));
  EXPECT_NE(case_key(c, c.cases()[1]), case_key(plain, plain.cases()[0]));
  EXPECT_EQ(c.cases()[1].name, "heaped-speed1000mm_s-gap80um-seed1");
}

TEST(SpreadSweep, TheFillIsSharedAcrossKeysOnlyTheSpreadReads) {
  const SpreadConfig c = parse(with_sweep(R"(sweep:
  blade_speeds_m_s: [1.0]
  layer_gaps_m: [80.0e-6]
  seeds: 1
  keys:
    analysis.heap_window_m: [150.0e-6, 200.0e-6]
    relax.max_time_s: [5.0e-4, 1.0e-3]
    geometry.blade_clearance: [21.0e-6, 28.0e-6]
)"));
  const std::vector<SpreadCase> cases = c.cases();
  ASSERT_EQ(cases.size(), 8u);
  for (const SpreadCase& a : cases)
    for (const SpreadCase& b : cases) {
      const bool same_clearance = c.geometry_for(a).blade_clearance == c.geometry_for(b).blade_clearance;
      EXPECT_EQ(fill_key(c, a) == fill_key(c, b), same_clearance) << a.name << " / " << b.name;
      EXPECT_EQ(case_key(c, a) == case_key(c, b), a.name == b.name);
    }
}

TEST(SpreadSweep, ARefusedValueIsReportedAtItsLineUnderTheKeyItSets) {
  const std::string text = with_sweep(R"(sweep:
  blade_speeds_m_s: [1.0]
  layer_gaps_m: [80.0e-6]
  seeds: 1
  keys:
    geometry.blade_clearance: [21.0e-6, -5.0e-6]
)");
  const pb::io::InputError e = error_of(text);
  EXPECT_EQ(e.key(), "geometry.blade_clearance");
  EXPECT_EQ(e.line(), line_of(text, "geometry.blade_clearance: [21.0e-6")) << e.what();
  EXPECT_NE(std::string(e.what()).find("sweep point 'blade_clearance-5e-06'"), std::string::npos) << e.what();

  const std::string unknown = with_sweep(R"(sweep:
  blade_speeds_m_s: [1.0]
  layer_gaps_m: [80.0e-6]
  seeds: 1
  variants:
    - name: rough
      set: {materials.powder.sliding_frictoin: 0.9}
)");
  const std::string message = error_of(unknown).what();
  EXPECT_NE(message.find("sliding_friction"), std::string::npos) << message;  // the nearest valid key
}

TEST(SpreadSweep, SweepsThatCannotMeanAnythingAreRefused) {
  const auto sweep_of = [](const std::string& keys) {
    return with_sweep("sweep:\n  blade_speeds_m_s: [1.0]\n  layer_gaps_m: [80.0e-6]\n  seeds: 1\n" + keys);
  };
  EXPECT_EQ(error_of(sweep_of("  keys: {sweep.seeds: [1, 2]}\n")).key(), "sweep.seeds");
  EXPECT_EQ(error_of(sweep_of("  keys: {geometry: [1, 2]}\n")).key(), "geometry");  // a map, not a value
  EXPECT_EQ(error_of(sweep_of("  keys: {fill.particles: 40}\n")).key(), "fill.particles");  // not a list
  EXPECT_EQ(error_of(sweep_of("  keys: {fill.particles: [40, 40]}\n")).key(), "fill.particles");
  EXPECT_EQ(error_of(sweep_of("  keys: {fill.particles: [[40], 50]}\n")).key(), "fill.particles[0]");
  EXPECT_EQ(error_of(sweep_of("  variants: [{name: a}, {name: a}]\n")).key(), "sweep.variants[1].name");
  EXPECT_EQ(error_of(sweep_of("  variants: [{name: 'a b'}]\n")).key(), "sweep.variants[0].name");
  EXPECT_EQ(error_of(sweep_of("  keys: {fill.particles: [40]}\n  variants: [{name: a, set: {fill.particles: 30}}]\n"))
                .key(),
            "fill.particles");
}

TEST(SpreadSweep, AggregationGroupsBySweepPoint) {
  const SpreadConfig c = parse(with_sweep(R"(sweep:
  blade_speeds_m_s: [1.0]
  layer_gaps_m: [80.0e-6]
  seeds: 2
  keys: {materials.powder.sliding_friction: [0.5, 0.9]}
)"));
  // Synthetic results: the reservoir keeps 0.2 + the seed / 100 at mu_s 0.5, 0.6 + ... at 0.9.
  std::vector<json> results;
  for (const SpreadCase& k : c.cases()) {
    json r;
    r["group"] = k.group;
    r["seed"] = k.seed;
    r["blade_speed_m_s"] = k.blade_speed;
    r["layer_gap_m"] = k.layer_gap;
    r["wall_time_s"] = 1.0;
    r["bed"] = {{"relative_density", json::array()}, {"layer_thickness_m", json::array()},
                {"mean_diameter_m", json::array()}, {"particles", json::array()}};
    const double base = k.point == 0 ? 0.2 : 0.6;
    r["reservoir"] = {{"mass_fraction", base + 0.01 * static_cast<double>(k.seed)},
                      {"mean_diameter_before_m", 25e-6}, {"mean_diameter_after_m", 24e-6}};
    r["heap"] = {{"steady_angle_deg", nullptr}, {"mass_at_deposition_start_kg", 0.0}};
    results.push_back(r);
  }
  const json groups = aggregate_spread(c, results);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0]["point"], "sliding_friction0p5");
  EXPECT_NEAR(groups[0]["reservoir_mass_fraction"]["mean"].get<double>(), 0.215, 1e-12);
  EXPECT_NEAR(groups[1]["reservoir_mass_fraction"]["mean"].get<double>(), 0.615, 1e-12);
  EXPECT_EQ(groups[1]["seeds"], json::array({1, 2}));
  EXPECT_DOUBLE_EQ(groups[1]["swept"]["materials.powder.sliding_friction"].get<double>(), 0.9);
}

TEST(SpreadSweep, AFinishedCaseCopiedIntoAVariantIsCountedUnderItsNewName) {
  namespace fs = std::filesystem;
  const SpreadConfig plain = parse(micro);
  const SpreadConfig c = parse(with_sweep(R"(sweep:
  blade_speeds_m_s: [1.0]
  layer_gaps_m: [80.0e-6]
  seeds: 1
  variants:
    - name: pocket
    - name: heaped
      set: {geometry.reservoir: heap}
)"));
  // The study file's finished case, as `powderbed spread` wrote it, copied in as pocket-<case>.
  const SpreadCase original = plain.cases()[0], copied = c.cases()[0];
  json r;
  r["case"] = original.name;
  r["group"] = original.group;
  r["seed"] = original.seed;
  r["blade_speed_m_s"] = original.blade_speed;
  r["layer_gap_m"] = original.layer_gap;
  r["case_key"] = case_key(plain, original);
  r["wall_time_s"] = 1.0;
  r["bed"] = {{"relative_density", json::array()}, {"layer_thickness_m", json::array()},
              {"mean_diameter_m", json::array()}, {"particles", json::array()}};
  r["reservoir"] = {{"mass_fraction", 0.7}, {"mean_diameter_before_m", 25e-6}, {"mean_diameter_after_m", 24e-6}};
  r["heap"] = {{"steady_angle_deg", 30.0}, {"mass_at_deposition_start_kg", 0.0}};
  const fs::path out = fs::temp_directory_path() / ("powderbed-test-sweep-copy-" + std::to_string(::getpid()));
  fs::remove_all(out);
  const fs::path dir = case_directory(out.string(), copied);
  fs::create_directories(dir);
  pb::io::write_json_file((dir / "result.json").string(), r);
  std::ofstream(dir / "result.h5") << "state";
  ASSERT_TRUE(case_finished(c, copied, dir.string()));
  const json summary = write_spread_summary(c, out.string());
  EXPECT_EQ(summary["cases"][0]["name"], copied.group);
  EXPECT_EQ(summary["cases"][0]["seeds"], json::array({1}));
  EXPECT_EQ(summary["cases"][1]["seeds"], json::array());
  const json renamed = pb::io::read_json_file((dir / "result.json").string());
  EXPECT_EQ(renamed["case"], copied.name);
  EXPECT_EQ(renamed["variant"], "pocket");
  EXPECT_TRUE(case_finished(c, copied, dir.string()));
  fs::remove_all(out);
}

// ---------------------------------------------------------------- feedstock readings

TEST(FeedstockReading, AHeapLiesOnOneUnbrokenTable) {
  SpreadingGeometry g;
  g.reservoir = FeedstockReading::heap;
  const SpreadingLayout heap = build_spreading_layout(g, 0);
  const SpreadingLayout pocket = build_spreading_layout(SpreadingGeometry{}, 0);
  EXPECT_DOUBLE_EQ(heap.feed_floor, heap.table_height);
  EXPECT_DOUBLE_EQ(pocket.feed_floor, 0.0);
  int tables_over_the_feed = 0;
  for (const pb::Wall& w : heap.walls) {
    EXPECT_NE(w.name, "rear_table");
    EXPECT_NE(w.name, "middle_table");
    if (w.name == "feed_table") {
      ++tables_over_the_feed;
      EXPECT_LT(w.box_min.x(), heap.blade_front_start - g.blade_width);  // under the parked blade
      EXPECT_DOUBLE_EQ(w.box_max.x(), heap.deposition_begin);            // up to the deposition pocket
      EXPECT_DOUBLE_EQ(w.box_max.z(), heap.table_height);
    }
  }
  EXPECT_EQ(tables_over_the_feed, 1);
  // Everything else stays: the same build plate and blade.
  EXPECT_DOUBLE_EQ(heap.build_plate_height, pocket.build_plate_height);
  EXPECT_DOUBLE_EQ(heap.blade_bottom, pocket.blade_bottom);
}

TEST(FeedstockReading, AFillHeightIsTheCountThatFillsTheFootprintAtTheSettledPacking) {
  std::string text = micro;
  const std::string count = "fill: {particles: 60,";
  text.replace(text.find(count), count.size(), "fill: {height_m: 100.0e-6, settled_packing: 0.5,");
  const SpreadConfig c = parse(text);
  // 150 x 70 um footprint, 100 um high, half solid; mean volume of 21 and 28 um at 50/50.
  const double mean_volume = 0.5 * M_PI / 6.0 * (std::pow(21e-6, 3) + std::pow(28e-6, 3));
  EXPECT_EQ(c.particles, static_cast<std::size_t>(std::llround(150e-6 * 70e-6 * 100e-6 * 0.5 / mean_volume)));
  EXPECT_DOUBLE_EQ(c.fill_height, 100e-6);
  std::string both = micro;
  both.replace(both.find(count), count.size(), "fill: {particles: 60, height_m: 1.0e-4,");
  EXPECT_EQ(error_of(both).key(), "fill.height_m");
}

TEST(FeedstockReading, SurfaceLevelIsTheMeanTopOfTheColumns) {
  // A row of 10 um spheres on a floor at z = 5 um (tops at 15 um) over [0, 100) um, and a second
  // row (tops at 25 um) on the spheres at x = 5 .. 45 um. Columns 20 um wide read 20, 20, 20, 10
  // and 10 um above the floor.
  std::vector<pb::Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 10; ++i) {
    x.emplace_back((10.0 * i + 5.0) * 1e-6, 0.0, 10e-6);
    r.push_back(5e-6);
    if (i < 5) {
      x.emplace_back((10.0 * i + 5.0) * 1e-6, 0.0, 20e-6);
      r.push_back(5e-6);
    }
  }
  x.emplace_back(150e-6, 0.0, 500e-6);  // outside the range: not read
  r.push_back(5e-6);
  EXPECT_NEAR(surface_level(x, r, 0.0, 100e-6, 20e-6, 5e-6), 16e-6, 1e-12);
  // An empty column reads the floor: (20 + 20 + 20 + 10 + 10 + 0) / 6.
  EXPECT_NEAR(surface_level(x, r, 0.0, 120e-6, 20e-6, 5e-6), 80e-6 / 6.0, 1e-12);
}
