#include "tasks/squeeze/squeeze_plant.hpp"

#include <cmath>

#include "twinrig/perception/random.hpp"

namespace twinrig::scenarios {

SqueezePlant::SqueezePlant(const SqueezeTask& task, std::uint64_t seed, sim::MujocoWorld& world) : hand_(world), object_(world) {
  if (task.rigid)
    object_.lock();  // a rigid object: the slices locked together
  else
    springs_ = std::make_unique<sim::ElastoPlasticJoints>(world, object_.joints(), task.material);
  // The repetition's variation, from the seed: the object's placement on the palm and the lighting.
  const SqueezeRandomisation& r = task.randomise;
  perception::SplitMix64 rng(seed ^ 0x706c6163656d656eULL);  // "placemen"
  const double dx = r.along_m * rng.uniform(-1.0, 1.0), dy = r.across_m * rng.uniform(-1.0, 1.0);
  const double yaw = r.yaw_deg * M_PI / 180.0 * rng.uniform(-1.0, 1.0);
  const double light = 1.0 + r.light * rng.uniform(-1.0, 1.0);
  object_.displace(dx, dy, yaw);
  sim::scale_lights(world, light);
  object_.set_colour(task.colour);
  world.forward();
}

void SqueezePlant::after_step() {
  if (springs_) springs_->after_step();
}

}  // namespace twinrig::scenarios
