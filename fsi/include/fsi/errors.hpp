// The errors of the fsi library: one hierarchy, one message format.
//
// Every message says what must be what and what it got:
//   BodyDef::density must be > 0, got -3
//   bodies[2].density must be > 0, got -3          (the value came from a scene file)
//   step 1042: fluid particle 17 at (0.1, 0.2, 0.3) m has a NaN velocity
// C++ input is named by its C++ field (BodyDef::density), scene input by its scene path.
//
// The lower layers (sph::FluidSystem, rigid::RigidWorld) throw their own sph::InputError,
// sph::StateError and rigid::InputError; fsi::World translates them at its boundary, so that a
// caller of World sees only fsi::Error.
#pragma once

#include <stdexcept>
#include <string>

namespace fsi {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad input: a definition, a scene file, an id of another world, a call at the wrong time.
class InputError : public Error {
 public:
  using Error::Error;
};

// The simulation's state went bad while running (NaN, runaway particles, a collapsing step,
// too much fluid lost). The message names the step.
class StateError : public Error {
 public:
  using Error::Error;
};

// A file could not be read or written (output, meshes, checkpoints).
class IoError : public Error {
 public:
  using Error::Error;
};

}  // namespace fsi
