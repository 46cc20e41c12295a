#pragma once
// Scene text the command-level tests share. Tests that quote line numbers of these scenes in
// expected messages depend on the exact text: change it only with them.
#include <string>

namespace pbtest {

// The paper's powder (Table 2) as the entry `powder:` of a scene's `materials:` map.
inline const std::string paper_powder_entry = R"(  powder:
    density: 9187
    youngs_modulus: 2.0e8
    poisson_ratio: 0.3
    restitution: 0.7
    sliding_friction: 0.7
    rolling_friction: 0.15
    cohesion_energy_density: 9.0e4
)";

// 20 particles dropped onto a floor: a valid scene that runs in a fraction of a second.
inline const std::string tiny_scene = "# 20 particles dropped onto a floor\nmaterials:\n" + paper_powder_entry + R"(domain: {min: [0, 0, 0], max: [3.0e-4, 3.0e-4, 3.0e-4]}
gravity: [0, 0, -9.81]
timestep_rayleigh_fraction: 0.15
duration: 2.0e-4
walls:
  - {type: plane, point: [0, 0, 0], normal: [0, 0, 1]}
insert:
  - count: 20
    region: {min: [0, 0, 0], max: [3.0e-4, 3.0e-4, 2.0e-4]}
    diameters: [2.0e-5, 3.0e-5]
    number_fractions: [0.5, 0.5]
    seed: 3
    material: powder
)";

}  // namespace pbtest
