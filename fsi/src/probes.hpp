// Probes: measurements of the fluid (World::read_probe, probes.csv). Private to fsi/.
#pragma once

#include <string>
#include <vector>

#include "fsi/world.hpp"

namespace fsi {


// Point: pressure and velocity by SPH interpolation with Shepard normalisation over the fluid
// particles within one support, sum_j f_j V_j W_j / sum_j V_j W_j with V_j = m_j / rho_j.
// Elevation: the highest z on the vertical line through (x, y) where the fluid's colour
// sum_j V_j W_j is >= 1/2 (at a flat free surface that is half a spacing above the last layer).
// Front: the largest coordinate of a fluid particle along the probe's signed axis.
// Elevation and front consider only fluid particles inside the probe's region [lo, hi].
std::vector<ProbeReading> read_probe(const sph::FluidSystem& fluid, const ProbeDef& probe);

}  // namespace fsi
