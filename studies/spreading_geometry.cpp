#include "spreading_geometry.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace pb::studies {

namespace {

Wall block(const char* name, const Vec3& lo, const Vec3& hi, double fillet, int material) {
  Wall w;
  w.name = name;
  w.shape = WallShape::box;
  w.box_min = lo;
  w.box_max = hi;
  w.fillet_radius = fillet;
  w.material = material;
  return w;
}

Wall plane(const char* name, const Vec3& point, const Vec3& normal, int material) {
  Wall w;
  w.name = name;
  w.shape = WallShape::plane;
  w.point = point;
  w.normal = normal;
  w.material = material;
  return w;
}

}  // namespace

void validate_geometry(const SpreadingGeometry& g) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument(what);
  };
  require(g.length_x > 0.0, "length_x must be > 0");
  require(g.width_y > 0.0, "width_y must be > 0");
  require(g.height_z > 0.0, "height_z must be > 0");
  require(g.accumulation_length > 0.0, "accumulation_length must be > 0");
  require(g.zone_gap > 0.0, "zone_gap must be > 0");
  require(g.deposition_length > 0.0, "deposition_length must be > 0");
  require(g.blade_width > 0.0, "blade_width must be > 0");
  require(g.layer_gap > 0.0, "layer_gap must be > 0");
  require(g.reservoir_depth > 0.0, "reservoir_depth must be > 0");
  require(g.fillet_radius >= 0.0, "fillet_radius must be >= 0");
  require(g.blade_fillet_radius >= 0.0 && 2.0 * g.blade_fillet_radius < g.blade_width,
          "blade_fillet_radius must be >= 0 and below half of blade_width");
  require(g.blade_start_clearance >= 0.0, "blade_start_clearance must be >= 0");
  require(g.blade_overrun > 0.0, "blade_overrun must be > 0");
  require(g.blade_clearance >= 0.0, "blade_clearance must be >= 0");
  require(g.layer_gap > g.blade_clearance,
          "layer_gap must exceed blade_clearance (the build plate lies below the tables)");
  require(g.layer_gap - g.blade_clearance < g.reservoir_depth,
          "layer_gap must be smaller than reservoir_depth (the build plate stands on the floor)");
  require(g.height_z > g.reservoir_depth + g.blade_clearance,
          "height_z must exceed reservoir_depth + blade_clearance (the blade's lower edge)");
  require(g.accumulation_start - g.blade_start_clearance - g.blade_width >= 0.0,
          "accumulation_start must leave room for the parked blade: >= blade_width + "
          "blade_start_clearance");
  const double deposition_end =
      g.accumulation_start + g.accumulation_length + g.zone_gap + g.deposition_length;
  require(deposition_end + g.blade_overrun <= g.length_x,
          "length_x must hold the blade's travel: accumulation_start + accumulation_length + "
          "zone_gap + deposition_length + blade_overrun <= length_x");
  require(2.0 * g.fillet_radius < std::min(g.zone_gap, g.layer_gap - g.blade_clearance),
          "fillet_radius must be below half of zone_gap and of the deposition pocket's depth "
          "(layer_gap - blade_clearance)");
}

SpreadingLayout build_spreading_layout(const SpreadingGeometry& g, int material) {
  SpreadingLayout s;
  s.width_y = g.width_y;
  s.table_height = g.reservoir_depth;
  s.build_plate_height = g.reservoir_depth + g.blade_clearance - g.layer_gap;
  s.accumulation_begin = g.accumulation_start;
  s.accumulation_end = s.accumulation_begin + g.accumulation_length;
  s.deposition_begin = s.accumulation_end + g.zone_gap;
  s.deposition_end = s.deposition_begin + g.deposition_length;
  s.blade_front_start = s.accumulation_begin - g.blade_start_clearance;
  s.blade_front_stop = s.deposition_end + g.blade_overrun;
  s.blade_bottom = s.table_height + g.blade_clearance;

  s.domain.min = Vec3(0.0, 0.0, -0.1 * g.reservoir_depth);
  s.domain.max = Vec3(g.length_x, g.width_y, g.height_z);
  s.domain.periodic = {false, true, false};

  // Blocks reach far past the periodic width and below the floor so that only their
  // top edges facing the powder are ever touched (and those are rounded).
  const double y_lo = -g.width_y, y_hi = 2.0 * g.width_y;
  const double below = -g.reservoir_depth;
  const double f = g.fillet_radius;
  const double margin = 4.0 * f;
  const double top = s.table_height;
  s.walls.push_back(plane("reservoir_floor", Vec3(0, 0, 0), Vec3::UnitZ(), material));
  s.walls.push_back(plane("rear_wall", Vec3(0, 0, 0), Vec3::UnitX(), material));
  if (g.reservoir == FeedstockReading::heap) {
    // One table from behind the parked blade to the deposition pocket: the feedstock lies on it.
    s.feed_floor = top;
    s.walls.push_back(block("feed_table", Vec3(-margin, y_lo, below), Vec3(s.deposition_begin, y_hi, top), f,
                            material));
  } else {
    s.walls.push_back(block("rear_table", Vec3(-margin, y_lo, below),
                            Vec3(s.accumulation_begin, y_hi, top), f, material));
    s.walls.push_back(block("middle_table", Vec3(s.accumulation_end, y_lo, below),
                            Vec3(s.deposition_begin, y_hi, top), f, material));
  }
  // The build plate runs under both neighbouring tables so that its own edges stay hidden.
  s.walls.push_back(block("build_plate", Vec3(s.deposition_begin - margin, y_lo, below),
                          Vec3(s.deposition_end + margin, y_hi, s.build_plate_height), f, material));
  s.walls.push_back(block("far_table", Vec3(s.deposition_end, y_lo, below),
                          Vec3(g.length_x + margin, y_hi, top), f, material));
  Wall blade = block("blade", Vec3(s.blade_front_start - g.blade_width, y_lo, s.blade_bottom),
                     Vec3(s.blade_front_start, y_hi, g.height_z + margin), g.blade_fillet_radius, material);
  s.blade = s.walls.size();
  s.walls.push_back(blade);
  return s;
}



}  // namespace pb::studies
