#pragma once
// Internal to the scene parser: the readers of the scene's lists (particles, inserts, walls).
#include <string>
#include <vector>

#include "io/scene.hpp"

namespace pb::io::detail {

struct MaterialIndex {
  std::vector<Material> materials;
  std::vector<std::string> names;
  int default_wall_material = -1;  // the first non-rigid material

  // Index of the material named by `key` of `reader`; rigid ones only if allow_rigid.
  int find(const MapReader& reader, const std::string& key, bool allow_rigid) const;
};

std::vector<SceneParticle> read_particles(const MapReader& root, const MaterialIndex& materials,
                                          const Domain& domain);
void read_insertions(const MapReader& root, const MaterialIndex& materials, const Domain& domain,
                     SceneConfig& scene);
std::vector<Wall> read_walls(const MapReader& root, const MaterialIndex& materials);

// The domain holds the largest particle along every non-periodic axis.
void check_particles_fit(const MapReader& root, const Domain& d, double largest_diameter);
// No two given particles overlap by more than the engine allows (max_overlap_fraction of the
// smaller radius, periodic images included); the error names both, at the later one's line.
void check_initial_overlaps(const MapReader& root, const Domain& d, const std::vector<SceneParticle>& particles,
                            double max_overlap_fraction);

// "[x, y, z]" for messages.
std::string format_vec3(const Vec3& v);

}  // namespace pb::io::detail
