// A body in a farfield box with the spacing `nefem mesh --farfield box:K --size H` gives it:
// H on the body, growing with the distance to it (sampled at H / 2) up to a tenth of the box.
#pragma once

#include <algorithm>
#include <memory>
#include <string>

#include "mesh/cad/distance.hpp"
#include "mesh/surface/spacing.hpp"

namespace nefem::test {

struct FlowDomain {
  cad::Model body, model;
  std::unique_ptr<cad::DistanceField> distance;  // the spacing's growth reads it
  std::unique_ptr<surface::Spacing> h;
};

/// The farfield box around `body` and the spacing `spacing` (its background raised to the cap
/// h_far = a tenth of the box), growing from H with the distance to the body.
inline FlowDomain flow_domain(const std::string& body, double box, surface::Spacing spacing,
                              double H) {
  FlowDomain d;
  d.body = cad::load_model(body);
  d.model = cad::make_farfield(d.body, {cad::FarfieldShape::Box, box});
  d.distance = std::make_unique<cad::DistanceField>(d.body, 0.5 * H);
  surface::Growth g;
  g.size = H;
  g.far = d.model.bbox().max_extent() / 10;
  g.distance = [dist = d.distance.get()](const Vec3& x) { return (*dist)(x); };
  g.distance_within = [dist = d.distance.get()](const Vec3& x, double cap) {
    return dist->within(x, cap);
  };
  spacing.set_background(std::max(H, g.far));
  spacing.set_growth(g);
  d.h = std::make_unique<surface::Spacing>(std::move(spacing));
  return d;
}

inline FlowDomain flow_domain(const std::string& body, double box, double H) {
  return flow_domain(body, box, surface::Spacing(H), H);
}

/// The same with a spacing file's sources, as `nefem mesh --farfield box:K --spacing FILE`: the
/// growth starts from the file's background.
inline FlowDomain flow_domain(const std::string& body, double box, surface::Spacing spacing) {
  const double H = spacing.background();
  return flow_domain(body, box, std::move(spacing), H);
}

}  // namespace nefem::test
