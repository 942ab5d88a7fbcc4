// chaindyn/api/store.hpp — simulation results in the data dir, shared by every replica.
//
// Layout: <data>/simulations/<id>/meta.json      (robot, options, status, warnings)
//                                 trajectory.bin (t, energy, q, qd, qdd, tau as doubles)
//                                 frames/<k>.png (rendered on first request)
// A result is written into a temp folder (files fsynced) and renamed into place, so a
// reader sees it completely or not at all, and an acknowledged id survives a crash.
// Ids are 32 hex characters (128 random bits).
#pragma once

#include <cstddef>
#include <filesystem>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace chaindyn::api {

struct StoredSimulation {
  std::string id;
  std::string robot;                 // robot name ("inline" for an inline URDF)
  std::string urdf;                  // the URDF it ran on (frames can be drawn after a delete)
  std::string urdf_path;             // file of a bundled/uploaded robot (mesh paths resolve there)
  std::vector<std::string> joints;   // joint names
  double dt = 0;
  int steps = 0;                     // steps requested
  int record_every = 1;
  std::string integrator;
  bool ok = true;
  int failed_step = -1;
  std::string message;
  std::vector<std::string> warnings;
  // frames: drawn at fps (requested, or 30 by default); `render` = rendering was requested
  bool render = false;
  double fps = 30;
  int width = 640, height = 480;
  std::string camera_json;           // the request's camera object, verbatim JSON ("" = auto)
  int frame_count = 0;
  // trajectory: rows = records
  std::vector<double> t, energy;
  MatrixXd q, qd, qdd, tau;
};
using SimulationPtr = std::shared_ptr<const StoredSimulation>;

class ResultStore {
 public:
  ResultStore(std::filesystem::path data_dir, std::size_t cache_size);

  bool enabled() const { return !dir_.empty(); }
  // Writes atomically; throws std::runtime_error (disk full, ...) on failure.
  void Save(const StoredSimulation& sim);
  // From memory or disk; nullptr if unknown.
  SimulationPtr Load(const std::string& id);
  static bool ValidId(const std::string& id);

  std::filesystem::path FramePath(const std::string& id, int k) const;
  bool ReadFrame(const std::string& id, int k, std::string& png) const;
  void WriteFrame(const std::string& id, int k, const std::string& png) const;

 private:
  std::filesystem::path dir_;
  std::size_t cache_size_;
  std::mutex mutex_;
  std::list<SimulationPtr> cache_;  // most recent first
};

}  // namespace chaindyn::api
