// From a validated scene to a ready simulation.
#include <stdexcept>

#include "io/scene.hpp"

namespace pb::io {

std::unique_ptr<Simulation> build_simulation(const SceneConfig& scene) {
  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(scene.materials, scene.walls, scene.settings);
    for (const SceneParticle& p : scene.particles)
      sim->add_particle(p.position, p.diameter, p.material, p.velocity, p.angular_velocity);
  } catch (const std::invalid_argument& e) {
    throw InputError(Location{scene.file, "", 0}, e.what());
  }
  for (std::size_t k = 0; k < scene.insertions.size(); ++k) {
    const InsertionSpec& spec = scene.insertions[k];
    std::vector<InsertedSphere> spheres;
    try {
      spheres = random_insertion(spec, scene.settings.domain, sim->particles(), sim->walls());
    } catch (const std::exception& e) {
      throw InputError(scene.insertion_sources[k], e.what());
    }
    sim->particles().reserve(sim->particles().size() + spheres.size());
    for (const InsertedSphere& s : spheres)
      sim->add_particle(s.position, s.diameter, spec.material, spec.velocity);
  }
  return sim;
}

}  // namespace pb::io
