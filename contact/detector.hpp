// chaindyn/contact/detector.hpp — the narrow phase behind core's CollisionDetector interface.
//
// Against the ground plane z = h (normal +z) every shape is exact and gives a contact
// manifold (own code: sphere 1 point, box its corners, cylinder the deepest rim point of each
// cap and three more 90 degrees apart, convex its vertices), with gaps up to the margin
// reported as speculative contacts. Between two shapes (self collision and fixed obstacles)
// FCL 0.7 computes the penetrating contacts (GJK/EPA through libccd for convex shapes, its
// primitive routines for sphere and box pairs); a bounding-sphere test prunes the pairs first.
#pragma once

#include <memory>
#include <vector>

#include "contact/geometry.hpp"
#include "core/contact.hpp"
#include "core/data.hpp"

namespace chaindyn::contact {

struct World {
  bool ground = true;
  double ground_height = 0;      // the plane z = ground_height in {s}, normal +z
  bool self = false;             // collisions between the robot's own links
  std::vector<Shape> obstacles;  // fixed, placement = T_{s,c}, body = -1
};

class Detector : public CollisionDetector {
 public:
  // shapes: the robot's (ShapesOf); pairs of shapes on the same body, or on a body and its
  // parent (joined by a joint; the fixed base counts as the parent of its children), never
  // collide. Shapes on the fixed base touch neither the ground nor the obstacles.
  Detector(const Model& model, std::vector<Shape> shapes, World world);
  ~Detector() override;

  void Detect(const Model& model, const Data& data, double margin, std::vector<ContactPoint>& contacts) override;

  // Leaves out of self collision the pairs of bodies whose shapes interpenetrate at the
  // configuration q (the reference pose, e.g. q = 0 within the limits), like the pairs an SRDF
  // disables as in collision by default: a pair that overlaps where the robot was designed to
  // stand is its geometry's approximation, not a contact. Returns the body pairs left out.
  std::vector<std::pair<int, int>> ExcludePairsTouchingAt(const Model& model, VecIn q);

  const std::vector<Shape>& shapes() const { return shapes_; }
  // The robot shape pairs tested for self collision (indices into shapes()).
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }

 private:
  struct Fcl;
  std::vector<Shape> shapes_;
  World world_;
  std::vector<std::pair<int, int>> self_pairs_;
  std::unique_ptr<Fcl> fcl_;
  std::vector<SE3> pose_;  // T_{s,c} of every robot shape at the last Detect
};

// The contacts of two shapes at world poses (FCL): normal pushes `a` away from `b`. Exposed
// for tests.
void ShapePairContacts(const Shape& a, const SE3& Ta, const Shape& b, const SE3& Tb, std::vector<ContactPoint>& out);
// The contacts of a shape at world pose T with the plane z = h (own code), gaps up to margin.
void PlaneContacts(const Shape& s, const SE3& T, double h, double margin, std::vector<ContactPoint>& out);

}  // namespace chaindyn::contact
