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

// "[x, y, z]" for messages.
std::string format_vec3(const Vec3& v);

}  // namespace pb::io::detail
