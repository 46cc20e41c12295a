#pragma once
// The points of a study's sweep besides blade speed, layer gap and seed:
//
//   sweep:
//     keys:                                 # every combination of these values
//       geometry.blade_clearance: [21.0e-6, 42.0e-6]
//       materials.powder.sliding_friction: [0.5, 0.7]
//     variants:                             # named sets of settings, one after the other
//       - name: pocket                      # no settings: the study file as it is
//       - name: heaped
//         set: {geometry.reservoir: heap, fill.particles: 3000}
//
// Points are the variants (or the study file alone) times the combinations of the keys. Each
// point's config is the study's with its settings applied, read by the same schema, so a bad
// value is reported at its line in the sweep, under the key it sets.
#include <vector>

#include "io/yaml_reader.hpp"
#include "studies/spread_config.hpp"

namespace pb::studies {

// The most cases a study may have (points x speeds x gaps x seeds).
inline constexpr std::size_t max_spread_cases = 100000;

// The points of `doc`'s sweep (its map is `sweep`); one unlabelled point without a config when
// neither sweep.keys nor sweep.variants is given. `cases_per_point` (speeds x gaps x seeds)
// bounds the whole study by max_spread_cases.
std::vector<SpreadPoint> read_sweep_points(const io::YamlDocument& doc, const io::MapReader& sweep,
                                           std::size_t cases_per_point);

// "blade_clearance2p1e-05": the key's last name and the value, as used in case names.
std::string setting_label(const SweptSetting& s);

}  // namespace pb::studies
