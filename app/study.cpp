#include "study.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "journal.h"
#include "parallel.h"

#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/raytrace/transport.h"
#include "glint/scenes/build.h"

namespace glint::app {

double bestCommonGain(const scenes::SceneDesc& d, scenes::SimulationModel model, const Vec3& p,
                      const std::function<double(std::size_t, std::size_t)>& power) {
  double s = 0;
  std::size_t c = 0;
  for (std::size_t e = 0; e < d.sensors.size(); ++e)
    for (std::size_t r = 0; r < d.sensors.size(); ++r) {
      const double P = power(e, r);
      if (P > 0) s += std::log(P / raytrace::idealPower(d, model, p, e, r)), ++c;
    }
  return c ? std::exp(s / double(c)) : std::nan("");
}

std::vector<localizer::Method> chooseMethods(const std::string& flag, const std::vector<std::string>& names) {
  std::vector<localizer::Method> chosen;
  for (const std::string& name : names) {
    if (name == "all") {
      chosen = localizer::methods();
      continue;
    }
    bool found = false;
    for (const auto& m : localizer::methods())
      if (m.name == name) chosen.push_back(m), found = true;
    if (!found)
      throw InputError(flag + ": unknown method \"" + name + "\" (methods: spheroid, sphere, hanebeck, trilateration, selig, ml, all)");
  }
  if (chosen.empty()) throw InputError(flag + ": no method given");
  return chosen;
}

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
                       std::int64_t samples, int threads, const ProgressFn& progress, const SweepJournal* journal) {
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
  auto fill = [&](std::size_t b, const double* v, std::size_t values) {
    const std::size_t b0 = b * block, count = values / (2 * cols);
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t k = 0; k < cols; ++k) {
        out.power(Eigen::Index(b0 + i), Eigen::Index(k)) = v[(i * cols + k) * 2];
        out.stderr_(Eigen::Index(b0 + i), Eigen::Index(k)) = v[(i * cols + k) * 2 + 1];
      }
    done += count;
  };
  // The journal: blocks already traced by an interrupted run, and the file to extend.
  std::string have(blocks, '\0');
  std::unique_ptr<Journal> jn;
  if (journal && isRoot()) {
    jn = std::make_unique<Journal>(journal->path,
                                   "glint-sweep-journal 1 " + journal->fingerprint + " streams " + std::to_string(streamOffset) +
                                       " positions " + std::to_string(total) + " samples " + std::to_string(samples),
                                   journal->resume);
    // Each line: the block index, then (power, stderr) of every pair of its positions.
    for (const auto& line : jn->lines()) {
      std::istringstream ls(line);
      std::size_t b = 0;
      if (!(ls >> b) || b >= blocks) continue;
      const std::size_t count = std::min(block, total - b * block);
      std::vector<double> v(count * cols * 2);
      bool ok = true;
      for (double& x : v) ok = ok && static_cast<bool>(ls >> x);
      if (!ok) continue;
      fill(b, v.data(), v.size());
      have[b] = 1;
    }
    if (jn->resumed()) {
      std::size_t n0 = 0;
      for (char c : have) n0 += c != 0;
      std::cerr << "resume: " << n0 << " of " << blocks << " blocks from " << journal->path << "\n";
    }
  }
  broadcastBytes(have);
  std::vector<std::size_t> todo;
  for (std::size_t b = 0; b < blocks; ++b)
    if (!have[b]) todo.push_back(b);
  distributeBlocks(
      todo.size(),
      [&](std::size_t k) {
        const std::size_t b0 = todo[k] * block;
        const std::vector<Vec3> ps(out.positions.begin() + long(b0), out.positions.begin() + long(std::min(total, b0 + block)));
        const auto res = t.simulateBlock(std::size_t(streamOffset + b0), ps);
        std::vector<double> v;
        for (const auto& r : res)
          for (std::size_t q = 0; q < cols; ++q) v.push_back(r.pairs[q].power), v.push_back(r.pairs[q].stderr_W);
        return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
      },
      [&](std::size_t k, const std::string& bytes) {
        std::vector<double> v(bytes.size() / sizeof(double));
        std::memcpy(v.data(), bytes.data(), bytes.size());
        fill(todo[k], v.data(), v.size());
        if (jn) {
          std::string line = std::to_string(todo[k]);
          char buf[32];
          for (double x : v) std::snprintf(buf, sizeof buf, " %.17g", x), line += buf;
          jn->append(line);
        }
        if (progress) progress(done, total);
      });
  jn.reset();  // closed; the caller removes it once its outputs are written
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
