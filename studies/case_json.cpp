#include "studies/case_json.hpp"

#include <algorithm>

namespace pb::studies::detail {

json sample_json(const PowderSample& s) {
  return {{"particles", s.particles}, {"mass_kg", s.mass}, {"mean_diameter_m", s.mean_diameter}};
}

namespace {

json number_or_null(bool valid, double value) { return valid ? json(value) : json(nullptr); }

}  // namespace

// The heap samples as parallel arrays: both angles (null where the sample failed a check), the
// fit's angle before the checks, why a sample failed, the crest, the toe and the fitted points.
json heap_series_json(const std::vector<HeapState>& heap, const std::vector<double>& time) {
  json s = {{"time_s", time}};
  for (const char* key : {"blade_front_x_m", "angle_deg", "chord_angle_deg", "unchecked_angle_deg", "verdict",
                          "problem", "mass_kg", "particles", "residual_rms_m", "crest_x_m", "crest_z_m", "toe_x_m",
                          "toe_z_m", "fit_points_x_m", "fit_points_z_m"})
    s[key] = json::array();
  for (const HeapState& h : heap) {
    s["blade_front_x_m"].push_back(h.blade_front);
    s["angle_deg"].push_back(number_or_null(h.angle_valid, h.angle_deg));
    s["chord_angle_deg"].push_back(number_or_null(h.chord_valid, h.chord_angle_deg));
    s["unchecked_angle_deg"].push_back(number_or_null(h.fitted, h.angle_deg));
    s["verdict"].push_back(to_string(h.verdict));
    s["problem"].push_back(h.problem);
    s["mass_kg"].push_back(h.mass);
    s["particles"].push_back(h.particles);
    s["residual_rms_m"].push_back(number_or_null(h.fitted, h.residual_rms));
    s["crest_x_m"].push_back(number_or_null(h.chord_found, h.crest_x));
    s["crest_z_m"].push_back(number_or_null(h.chord_found, h.crest_z));
    s["toe_x_m"].push_back(number_or_null(h.chord_found, h.toe_x));
    s["toe_z_m"].push_back(number_or_null(h.chord_found, h.toe_z));
    s["fit_points_x_m"].push_back(h.point_x);
    s["fit_points_z_m"].push_back(h.point_z);
  }
  return s;
}

// How many samples failed each check.
json rejected_counts(const json& series) {
  json counts = json::object();
  for (HeapVerdict v : {HeapVerdict::too_small, HeapVerdict::no_slope, HeapVerdict::climbs_face,
                        HeapVerdict::rough_fit})
    counts[to_string(v)] = std::count(series["verdict"].begin(), series["verdict"].end(), to_string(v));
  return counts;
}

json heap_json(const json& series, const SteadyHeap& steady, const SpreadAnalysisSettings& a,
               double mean_diameter, double mass_at_deposition_start) {
  const HeapChecks& c = a.heap_checks;
  return {{"series", series},
          {"plateau_found", steady.found},
          {"plateau_reason", steady.reason},
          {"steady_window_x_m", steady.found ? json({steady.x_from, steady.x_to}) : json(nullptr)},
          {"steady_window_samples", steady.found ? json({steady.first, steady.last}) : json(nullptr)},
          {"steady_angle_deg", number_or_null(steady.angle.count > 0, steady.angle.mean)},
          {"steady_angle_std_deg", steady.angle.std},
          {"steady_samples", steady.angle.count},
          {"steady_chord_angle_deg", number_or_null(steady.chord.count > 0, steady.chord.mean)},
          {"steady_chord_angle_std_deg", steady.chord.std},
          {"steady_chord_samples", steady.chord.count},
          {"rejected_samples", rejected_counts(series)},
          {"mass_at_deposition_start_kg", mass_at_deposition_start},
          {"sample_distance_m", a.heap_sample_distance},
          {"window_m", a.heap_window},
          {"min_displacement_m", a.heap_min_displacement},
          {"mean_diameter_m", mean_diameter},
          {"min_particles", c.min_particles},
          {"min_mass_kg", c.min_mass},
          {"max_residual_diameters", c.max_residual_diameters},
          {"face_margin_diameters", c.face_margin_diameters},
          {"plateau_tolerance_deg", a.plateau.tolerance_deg},
          {"plateau_travel_m", a.plateau.travel}};
}

json bed_json(const BedProfile& bed) {
  json slices = json::array(), rd = json::array(), lt = json::array(), md = json::array(), np = json::array(),
       centres = json::array();
  for (const BedSlice& s : bed.slices) {
    slices.push_back({{"x_begin_m", s.x_begin},
                      {"x_end_m", s.x_end},
                      {"particles", s.particles},
                      {"mass_kg", s.mass},
                      {"relative_density", s.relative_density},
                      {"layer_thickness_m", s.layer_thickness},
                      {"coverage", s.coverage},
                      {"surface_particles", s.surface_particles},
                      {"mean_diameter_m", s.mean_diameter}});
    rd.push_back(s.relative_density);
    lt.push_back(s.layer_thickness);
    md.push_back(s.mean_diameter);
    np.push_back(s.particles);
    centres.push_back(0.5 * (s.x_begin + s.x_end));
  }
  return {{"sub_regions", slices},        {"x_centre_m", centres},         {"relative_density", rd},
          {"layer_thickness_m", lt},      {"mean_diameter_m", md},         {"particles", np},
          {"total_particles", bed.particles}, {"total_mass_kg", bed.mass}, {"surface_cell_m", bed.surface_cell}};
}

json layout_json(const SpreadConfig& cfg, const SpreadingLayout& l) {
  return {{"accumulation_x_m", {l.accumulation_begin, l.accumulation_end}},
          {"deposition_x_m", {l.deposition_begin, l.deposition_end}},
          {"table_height_m", l.table_height},
          {"feedstock", cfg.geometry.reservoir == FeedstockReading::heap ? "heap" : "pocket"},
          {"feed_floor_m", l.feed_floor},
          {"blade_bottom_m", l.blade_bottom},
          {"build_plate_height_m", l.build_plate_height},
          {"blade_front_start_x_m", l.blade_front_start},
          {"blade_front_stop_x_m", l.blade_front_stop},
          {"width_y_m", l.width_y}};
}

double crushed_mass(const std::vector<Crushed>& crushed) {
  double m = 0.0;
  for (const Crushed& k : crushed) m += k.mass;
  return m;
}

json crushed_json(const std::vector<Crushed>& crushed) {
  json particles = json::array();
  for (const Crushed& k : crushed)
    particles.push_back({{"id", k.id},
                         {"diameter_m", k.diameter},
                         {"time_s", k.time},
                         {"position_m", {k.position.x(), k.position.y(), k.position.z()}},
                         {"blade_front_x_m", k.blade_front},
                         {"wall", k.wall},
                         {"partner_id", k.partner_id}});
  return {{"count", crushed.size()}, {"mass_kg", crushed_mass(crushed)}, {"particles", particles}};
}

}  // namespace pb::studies::detail
