#include "vibrobed/core/intruder_sample.hpp"

namespace vibrobed {

IntruderSample intruder_sample(const std::optional<DiskState>& intruder, double width_m,
                               bool periodic_x, double granule_diameter_m, double granule_mass_kg,
                               double t_s, double inserted_at_s) {
  IntruderSample s;
  s.t_s = t_s;
  if (!intruder) return s;
  const DiskState& d = *intruder;
  s.present = true;
  s.id = d.intruder_id;
  s.inserted_at_s = inserted_at_s;
  s.x_m = d.position_m.x();
  s.x_unwrapped_m =
      d.position_m.x() + (periodic_x ? static_cast<double>(d.image_x) * width_m : 0.0);
  s.y_m = d.position_m.y();
  s.vx_mps = d.velocity_mps.x();
  s.vy_mps = d.velocity_mps.y();
  s.theta_rad = d.theta_rad;
  s.omega_radps = d.omega_radps;
  s.diameter_ratio = granule_diameter_m > 0.0 ? 2.0 * d.radius_m / granule_diameter_m : 0.0;
  s.mass_ratio = granule_mass_kg > 0.0 ? d.mass_kg / granule_mass_kg : 0.0;
  s.bottom_height_m = d.position_m.y() - d.radius_m;
  return s;
}

IntruderSample intruder_sample(const Engine& engine, std::uint32_t trial) {
  std::optional<DiskState> intruder;
  if (const auto index = engine.intruder_index()) intruder = engine.disk(*index);
  const Scene& scene = engine.scene();
  IntruderSample s =
      intruder_sample(intruder, engine.width_m(), scene.periodic_x, scene.granule_diameter_m,
                      scene.granule_mass_kg, engine.time(), engine.intruder_inserted_at_s());
  s.trial = trial;
  return s;
}

std::vector<IntruderSample> intruder_samples(const Engine& engine, std::uint32_t trial) {
  std::vector<IntruderSample> out;
  const Scene& scene = engine.scene();
  for (const IntruderInfo& in : engine.intruders()) {
    if (!in.present) continue;
    IntruderSample s = intruder_sample(engine.disk(in.index), engine.width_m(), scene.periodic_x,
                                       scene.granule_diameter_m, scene.granule_mass_kg,
                                       engine.time(), in.inserted_at_s);
    s.trial = trial;
    out.push_back(s);
  }
  return out;
}

}  // namespace vibrobed
