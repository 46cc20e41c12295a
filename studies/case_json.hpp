#pragma once
// The parts of a spreading case's result.json that are a function of one measurement: a powder
// sample, the heap's series and its steady angle, the bed's sub-regions, the layout, the crushed
// particles (studies/spread_study.cpp assembles them).
#include <vector>

#include <nlohmann/json.hpp>

#include "studies/bed_analysis.hpp"
#include "studies/case_stages.hpp"
#include "studies/spread_config.hpp"
#include "studies/spreading_geometry.hpp"

namespace pb::studies::detail {

json sample_json(const PowderSample& s);
// The heap samples as parallel arrays: both angles (null where the sample failed a check), the
// fit's angle before the checks, why a sample failed, the crest, the toe and the fitted points.
json heap_series_json(const std::vector<HeapState>& heap, const std::vector<double>& time);
// How many samples failed each check.
json rejected_counts(const json& series);
// The heap's record: the series, the plateau and its steady angles, the reading's settings.
json heap_json(const json& series, const SteadyHeap& steady, const SpreadAnalysisSettings& a, double mean_diameter,
               double mass_at_deposition_start);
json bed_json(const BedProfile& bed);
json layout_json(const SpreadConfig& cfg, const SpreadingLayout& layout);
double crushed_mass(const std::vector<Crushed>& crushed);
json crushed_json(const std::vector<Crushed>& crushed);

}  // namespace pb::studies::detail
