// chaindyn/bench/peer_model.hpp — a chaindyn Model in plain doubles, for the peers (DART,
// MuJoCo), whose files are compiled apart from chaindyn's headers (DART: its own Eigen ABI).
#pragma once

#include <vector>

namespace chaindyn::bench {

struct PeerBody {
  int parent = -1;        // lambda(i), -1 = base
  double M[16] = {};      // M_{lambda(i),i}, row-major 4x4
  double A[6] = {};       // unit screw axis in {i}, (omega, v)
  bool prismatic = false;
  double mass = 0;        // kg
  double com[3] = {};     // m, in {i}
  double Ic[9] = {};      // kg m^2 about the COM, row-major, axes of {i}
};

struct PeerModel {
  std::vector<PeerBody> bodies;
  double gravity[3] = {0, 0, -9.81};
};

}  // namespace chaindyn::bench
