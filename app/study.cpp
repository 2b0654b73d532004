#include "study.h"

#include <cstring>

#include "parallel.h"

#include "glint/optics/error.h"
#include "glint/raytrace/transport.h"
#include "glint/scenes/build.h"

namespace glint::app {

localizer::Array arrayOf(const scenes::SceneDesc& d) {
  localizer::Array a;
  for (const auto& s : d.sensors) {
    a.names.push_back(s.name);
    a.emitters.push_back(s.emitterPosition());
    a.receivers.push_back(s.receiverPosition());
  }
  return a;
}

std::vector<Vec3> sensorNormals(const scenes::SceneDesc& d) {
  std::vector<Vec3> n;
  for (const auto& s : d.sensors) n.push_back(s.normal);
  return n;
}

SweepPowers traceSweep(const scenes::SceneDesc& d, const scenes::PositionSet& sweep, std::uint64_t streamOffset,
                       std::int64_t samples, int threads, const ProgressFn& progress) {
  raytrace::TraceOptions topt;
  topt.samples = samples;
  topt.maxBounces = int(d.simulation.maxBounces);
  topt.seed = d.simulation.seed;
  topt.threads = threads;
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  const raytrace::Transport t(d, g, topt);
  const std::size_t n = d.sensors.size(), total = sweep.size(), block = raytrace::kRaytraceBlock;
  SweepPowers out;
  out.power.resize(Eigen::Index(total), Eigen::Index(n * n));
  out.stderr_.resize(Eigen::Index(total), Eigen::Index(n * n));
  for (std::size_t i = 0; i < total; ++i) out.positions.push_back(sweep.at(i));
  // Blocks of positions on this process or across the MPI ranks (parallel.h); the matrices
  // are then sent to every rank, so all ranks go on with the same data.
  const std::size_t blocks = (total + block - 1) / block, cols = n * n;
  std::size_t done = 0;
  distributeBlocks(
      blocks,
      [&](std::size_t b) {
        const std::size_t b0 = b * block;
        const std::vector<Vec3> ps(out.positions.begin() + long(b0), out.positions.begin() + long(std::min(total, b0 + block)));
        const auto res = t.simulateBlock(std::size_t(streamOffset + b0), ps);
        std::vector<double> v;
        for (const auto& r : res)
          for (std::size_t k = 0; k < cols; ++k) v.push_back(r.pairs[k].power), v.push_back(r.pairs[k].stderr_W);
        return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
      },
      [&](std::size_t b, const std::string& bytes) {
        const std::size_t b0 = b * block, count = bytes.size() / sizeof(double) / (2 * cols);
        std::vector<double> v(bytes.size() / sizeof(double));
        std::memcpy(v.data(), bytes.data(), bytes.size());
        for (std::size_t i = 0; i < count; ++i)
          for (std::size_t k = 0; k < cols; ++k) {
            out.power(Eigen::Index(b0 + i), Eigen::Index(k)) = v[(i * cols + k) * 2];
            out.stderr_(Eigen::Index(b0 + i), Eigen::Index(k)) = v[(i * cols + k) * 2 + 1];
          }
        done += count;
        if (progress) progress(done, total);
      });
  if (worldSize() > 1) {
    std::string bytes;
    if (isRoot()) {
      bytes.resize(std::size_t(out.power.size() + out.stderr_.size()) * sizeof(double));
      std::memcpy(bytes.data(), out.power.data(), std::size_t(out.power.size()) * sizeof(double));
      std::memcpy(bytes.data() + std::size_t(out.power.size()) * sizeof(double), out.stderr_.data(),
                  std::size_t(out.stderr_.size()) * sizeof(double));
    }
    broadcastBytes(bytes);
    std::memcpy(out.power.data(), bytes.data(), std::size_t(out.power.size()) * sizeof(double));
    std::memcpy(out.stderr_.data(), bytes.data() + std::size_t(out.power.size()) * sizeof(double),
                std::size_t(out.stderr_.size()) * sizeof(double));
  }
  return out;
}

localizer::CalibratedModel loadModelFor(const std::string& path, const localizer::Array& a) {
  localizer::CalibratedModel m = localizer::loadCalibratedModel(path);
  if (m.names != a.names) throw InputError(path + ": sensors: the model's sensors are not the scene's (names and order)");
  for (std::size_t i = 0; i < a.size(); ++i)
    if ((m.emitters[i] - a.emitters[i]).norm() > 1e-6 || (m.receivers[i] - a.receivers[i]).norm() > 1e-6)
      throw InputError(path + ": sensors[" + std::to_string(i) + "]: " + a.names[i] +
                       " is not where the scene puts it (the model was calibrated for another layout)");
  return m;
}

}  // namespace glint::app
