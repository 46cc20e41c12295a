#pragma once
// The recoater geometry of the paper's Table 1 and our reading of its Figure 1
// (docs/spreading-geometry.md). x: spreading direction, y: periodic width, z: up.
// z = 0 is the reservoir floor; the table surface is at z = reservoir_depth; the build plate of the
// deposition pocket is one layer gap below the table; the blade's lower edge runs on the table level.
#include <cstddef>
#include <vector>

#include "core/domain.hpp"
#include "core/material.hpp"
#include "core/walls.hpp"

namespace pb::studies {

// How the feedstock is held before the pass (the paper's Figure 1 is not in its text).
enum class FeedstockReading {
  pocket,  // in a pocket reservoir_depth below the tables, the blade passing over it
  heap,    // heaped on a flat table in front of the parked blade (no pocket)
};

struct SpreadingGeometry {
  double length_x = 3250e-6;             // L_x
  double width_y = 175e-6;               // L_y (periodic)
  double height_z = 1125e-6;             // L_z
  double accumulation_length = 1250e-6;  // L_acc, the reservoir pocket
  double zone_gap = 150e-6;              // L_in, table between the zones
  double deposition_length = 1250e-6;    // L_dep, the deposition pocket
  double blade_width = 250e-6;           // W_blade
  double layer_gap = 100e-6;             // H_layer: blade lower edge to build plate
  // Our choices where Table 1 is silent:
  FeedstockReading reservoir = FeedstockReading::pocket;
  // The pocket's floor below the table surface. With a heap the table is unbroken from behind
  // the parked blade to the deposition pocket, and this is only the table's height above z = 0.
  double reservoir_depth = 250e-6;
  double accumulation_start = 300e-6;   // x where the reservoir begins (blade parks before it)
  double blade_start_clearance = 25e-6; // gap between the parked blade and the reservoir edge
  double fillet_radius = 10e-6;         // rounded edges of the tables and the build plate
  // The blade's edges are rounded less: a particle caught at the reservoir's far edge between a
  // well-rounded blade corner (whose surface normal there points down) and the table's corner
  // sits in a narrow frictional wedge that locks (mu_s 0.7) and is crushed. Behind a nearly
  // square blade face it is pushed horizontally and slides up over the rounded table corner.
  double blade_fillet_radius = 2e-6;
  // Height of the blade's lower edge above the table surface; the build plate stays layer_gap
  // below the blade's lower edge, i.e. layer_gap - blade_clearance below the tables. With no
  // clearance (the blade gliding on the tables) the powder straddling the table level at the
  // reservoir's far rim is wedged between the blade and the rim and jams (blow-ups within a few
  // hundred um of travel); a clearance of the largest diameter (42 um) lets every particle under
  // the blade pass over the rims, and no particle touching the blade's face can be wedged
  // against a rim (its centre is above it). docs/spreading-geometry.md.
  double blade_clearance = 42e-6;
  // How far the blade's leading face travels past the end of the deposition pocket before it
  // stops. The default puts the blade's trailing face past the pocket (the whole pocket is
  // swept) and its leading face 25 um short of the domain end: 300 + 1250 + 150 + 1250 + 300 =
  // L_x with the blade parked 25 um before the reservoir.
  double blade_overrun = 275e-6;
};

// Throws std::invalid_argument naming the first field that makes the layout impossible
// (non-positive sizes, zones or blade travel outside the domain, a layer gap deeper than the table).
void validate_geometry(const SpreadingGeometry& g);

struct SpreadingLayout {
  Domain domain;
  std::vector<Wall> walls;
  std::size_t blade = 0;  // index of the blade in walls
  double table_height = 0.0;
  double feed_floor = 0.0;  // z the feedstock rests on: the pocket's floor, or the table with a heap
  double build_plate_height = 0.0;
  double accumulation_begin = 0.0, accumulation_end = 0.0;
  double deposition_begin = 0.0, deposition_end = 0.0;
  double blade_front_start = 0.0;  // x of the blade's leading face when parked
  double blade_front_stop = 0.0;   // x of the blade's leading face when it stops
  double blade_bottom = 0.0;       // z of the blade's lower edge (table_height + blade_clearance)
  double width_y = 0.0;            // periodic width
};

// Walls are solid rounded boxes (and two planes); `wall_material` indexes the materials.
SpreadingLayout build_spreading_layout(const SpreadingGeometry& g, int wall_material);



}  // namespace pb::studies
