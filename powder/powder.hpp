#pragma once
// The powder of a virtual experiment or a spreading study: the particles' and the wall's materials,
// the size distribution, the time step. The calibration's experiments (calibration/repose.hpp,
// calibration/slip.hpp) take one of these, a geometry and a seed, so that a calibration can vary
// the materials with the same initial cloud (common random numbers); the spreading studies take
// the paper's powder from here.
#include <string>
#include <vector>

#include "core/material.hpp"

namespace pb::powder {

struct PowderSpec {
  Material powder;                       // the particles
  Material wall;                         // the base (repose) and the plate (slip)
  std::vector<double> diameters;         // m
  std::vector<double> number_fractions;  // sum to 1
  double timestep = 4e-8;                // s; <= 0: timestep_rayleigh_fraction of T_R
  double timestep_rayleigh_fraction = 0.0;

  double mean_diameter() const;     // number mean, m (the paper's D_m, 25 um)
  double mean_volume() const;       // number mean particle volume, m3
  double smallest_diameter() const;
  double largest_diameter() const;
  // Throws std::invalid_argument naming the first inconsistency.
  void validate() const;
};

// The paper's Inconel 718 powder with its calibrated set (Table 2; mu_s 0.7, k 9e4 J/m3), and its
// discrete size distribution: 13, 21, 28, 42 µm at number fractions .2 .2 .5 .1.
Material paper_powder();
std::vector<double> paper_diameters();
std::vector<double> paper_number_fractions();

// The paper's Inconel 718 powder (Table 2, mu_s 0.7, k 9e4 J/m3) and distribution, on a wall of
// the same material (the paper's LIGGGHTS input used one atom type for powder and walls).
PowderSpec paper_powder_spec();

// The resolved time step (choose_timestep on the smallest particle); `warning` gets its warning.
double resolve_timestep(const PowderSpec& powder, std::string* warning = nullptr);

}  // namespace pb::powder
