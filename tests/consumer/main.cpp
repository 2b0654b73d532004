// consumer SCENE: simulates a scene through the installed library, ideal and ray-traced, and
// checks the ideal powers against 000 eq. 1 written out here.
#include <cmath>
#include <cstdio>

#include "glint/scenes/scene_parser.h"
#include "glint/studies/array.h"
#include "glint/studies/simulate.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer SCENE\n");
    return 2;
  }
  using namespace glint;
  const scenes::SceneDesc d = scenes::parseSceneFile(argv[1], {"simulation.samples=2000"});
  studies::SimulateOptions o;
  const studies::SimulationResult ideal = studies::simulate(d, o);
  const localizer::Array a = studies::arrayOf(d);
  const std::size_t n = a.size();
  double worst = 0;
  for (std::size_t i = 0; i < ideal.positions.size(); ++i)
    for (std::size_t k = 0; k < n * n; ++k) {
      const Vec3 p = ideal.positions[i];
      const double s = (p - a.emitters[k / n]).norm() + (p - a.receivers[k % n]).norm();
      worst = std::max(worst, std::abs(ideal.power(Eigen::Index(i), Eigen::Index(k)) * s * s / d.simulation.gain - 1));
    }
  o.model = scenes::SimulationModel::Raytrace;
  const studies::SimulationResult traced = studies::simulate(d, o);
  std::printf("consumer: %zu positions x %zu pairs; ideal vs eq. 1: %.3g; ray-traced P(F1 -> F1) = %.6g W\n",
              ideal.positions.size(), n * n, worst, traced.power(0, 0));
  return worst < 1e-12 && traced.power(0, 0) > 0 ? 0 : 1;
}
