#include "services/motion/core/free_space_planner.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <mutex>
#include <random>
#include <utility>

#include "ompl/base/MotionValidator.h"
#include "ompl/base/PlannerTerminationCondition.h"
#include "ompl/base/ProblemDefinition.h"
#include "ompl/base/SpaceInformation.h"
#include "ompl/base/StateSampler.h"
#include "ompl/base/spaces/RealVectorStateSpace.h"
#include "ompl/geometric/PathGeometric.h"
#include "ompl/geometric/SimpleSetup.h"
#include "ompl/geometric/planners/informedtrees/BITstar.h"
#include "ompl/geometric/planners/prm/PRM.h"
#include "ompl/geometric/planners/rrt/RRTConnect.h"
#include "ompl/geometric/planners/rrt/RRTstar.h"
#include "ompl/util/Console.h"

namespace cell::motion::internal {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void QuietOmpl() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_NONE); });
}

Eigen::VectorXd ToEigen(const ob::State* s, int dof) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return Eigen::Map<const Eigen::VectorXd>(v->values, dof);
}

void FromEigen(const Eigen::VectorXd& q, ob::State* s) {
  auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  for (int i = 0; i < q.size(); ++i) v->values[i] = q[i];
}

// Uniform sampling from our own seeded generator, so that a request's plan depends only on its
// seed (OMPL's own generators draw their seeds from a process-wide sequence).
class SeededSampler : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, uint64_t seed) : ob::StateSampler(space), gen_(seed) {
    const auto* rv = space->as<ob::RealVectorStateSpace>();
    low_ = rv->getBounds().low;
    high_ = rv->getBounds().high;
  }
  void sampleUniform(ob::State* state) override {
    auto* v = state->as<ob::RealVectorStateSpace::StateType>();
    for (size_t i = 0; i < low_.size(); ++i) {
      v->values[i] = std::uniform_real_distribution<double>(low_[i], high_[i])(gen_);
    }
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    auto* v = state->as<ob::RealVectorStateSpace::StateType>();
    const auto* n = near->as<ob::RealVectorStateSpace::StateType>();
    for (size_t i = 0; i < low_.size(); ++i) {
      const double lo = std::max(low_[i], n->values[i] - distance);
      const double hi = std::min(high_[i], n->values[i] + distance);
      v->values[i] = std::uniform_real_distribution<double>(lo, hi)(gen_);
    }
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stddev) override {
    auto* v = state->as<ob::RealVectorStateSpace::StateType>();
    const auto* m = mean->as<ob::RealVectorStateSpace::StateType>();
    for (size_t i = 0; i < low_.size(); ++i) {
      const double x = std::normal_distribution<double>(m->values[i], stddev)(gen_);
      v->values[i] = std::clamp(x, low_[i], high_[i]);
    }
  }

 private:
  std::mt19937_64 gen_;
  std::vector<double> low_, high_;
};

// Edge checks at a metric step through the StateChecker.
class MetricMotionValidator : public ob::MotionValidator {
 public:
  MetricMotionValidator(const ob::SpaceInformationPtr& si, StateChecker* checker, double step)
      : ob::MotionValidator(si), checker_(checker), step_(step), dof_(checker->dof()) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok = checker_->MotionFree(ToEigen(s1, dof_), ToEigen(s2, dof_), step_, true);
    ok ? ++valid_ : ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const Eigen::VectorXd a = ToEigen(s1, dof_), b = ToEigen(s2, dof_);
    const int n = checker_->Intervals(a, b, step_);
    for (int k = 1; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      if (!checker_->IsFree(a + s * (b - a))) {
        const double back = static_cast<double>(k - 1) / n;
        if (last_valid.first != nullptr) FromEigen(a + back * (b - a), last_valid.first);
        last_valid.second = back;
        ++invalid_;
        return false;
      }
    }
    ++valid_;
    return true;
  }

 private:
  StateChecker* checker_;
  double step_;
  int dof_;
};

ob::PlannerPtr MakePlanner(PlannerKind kind, const ob::SpaceInformationPtr& si) {
  switch (kind) {
    case PlannerKind::kRrtStar:
      return std::make_shared<og::RRTstar>(si);
    case PlannerKind::kPrm:
      return std::make_shared<og::PRM>(si);
    case PlannerKind::kBitStar:
      return std::make_shared<og::BITstar>(si);
    case PlannerKind::kDefault:
    case PlannerKind::kRrtConnect:
      break;
  }
  return std::make_shared<og::RRTConnect>(si);
}

std::shared_ptr<ob::RealVectorStateSpace> MakeSpace(const FreeSpaceRequest& request) {
  const int dof = static_cast<int>(request.start.size());
  auto space = std::make_shared<ob::RealVectorStateSpace>(dof);
  ob::RealVectorBounds bounds(dof);
  for (int i = 0; i < dof; ++i) {
    bounds.setLow(i, request.lower[i]);
    bounds.setHigh(i, request.upper[i]);
  }
  space->setBounds(bounds);
  return space;
}

std::vector<Eigen::VectorXd> PathStates(const og::PathGeometric& path, int dof) {
  std::vector<Eigen::VectorXd> out;
  for (size_t i = 0; i < path.getStateCount(); ++i) out.push_back(ToEigen(path.getState(i), dof));
  return out;
}

bool AllEdgesFree(StateChecker& checker, const std::vector<Eigen::VectorXd>& path, double step) {
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    if (!checker.MotionFree(path[i], path[i + 1], step, true)) return false;
  }
  return true;
}

// One search with OMPL at `search_step`; the raw path or an empty vector.
std::vector<Eigen::VectorXd> Search(StateChecker& search, const FreeSpaceRequest& request,
                                    double search_step, Clock::time_point t0,
                                    FreeSpaceResult* result) {
  const int dof = static_cast<int>(request.start.size());
  auto space = MakeSpace(request);
  const uint64_t seed = request.seed;
  space->setStateSamplerAllocator([seed](const ob::StateSpace* s) -> ob::StateSamplerPtr {
    return std::make_shared<SeededSampler>(s, seed);
  });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker(
      [&search, dof](const ob::State* s) { return search.IsFree(ToEigen(s, dof)); });
  si->setMotionValidator(std::make_shared<MetricMotionValidator>(si, &search, search_step));
  si->setup();
  ob::ScopedState<> start(space), goal(space);
  FromEigen(request.start, start.get());
  FromEigen(request.goal, goal.get());
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal);
  ob::PlannerPtr planner = MakePlanner(request.planner, si);
  planner->setProblemDefinition(pdef);
  planner->setup();
  // Short tree extensions: with edges checked at a coarse metric step, many short edges cost
  // less than few long ones (a long edge into an obstacle is wasted), measured on MBM.
  if (request.range_fraction > 0) {
    const double range = request.range_fraction * si->getMaximumExtent();
    if (auto* rrt = dynamic_cast<og::RRTConnect*>(planner.get())) rrt->setRange(range);
    if (auto* star = dynamic_cast<og::RRTstar*>(planner.get())) star->setRange(range);
  }
  ob::PlannerTerminationCondition ptc(
      [&] { return (request.stop && request.stop()) || Since(t0) > request.timeout_s; });
  ob::PlannerStatus status = planner->solve(ptc);
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution()) {
    if (request.stop && request.stop()) {
      result->status = FreeSpaceResult::Status::kStopped;
      result->reason = "planning stopped (deadline or cancellation)";
    } else if (Since(t0) > request.timeout_s) {
      result->status = FreeSpaceResult::Status::kTimeout;
      result->reason =
          "no path found within the planning budget of " + std::to_string(request.timeout_s) + " s";
    } else {
      result->status = FreeSpaceResult::Status::kNoPath;
      result->reason = "the planner ended without a path (" + status.asString() + ")";
    }
    return {};
  }
  const auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  return PathStates(*path, dof);
}

}  // namespace

std::vector<Eigen::VectorXd> ShortcutPath(StateChecker& checker, std::vector<Eigen::VectorXd> path,
                                          double step, const ShortcutOptions& options,
                                          const std::function<bool()>& stop) {
  if (path.size() < 3) return path;
  // Edge cost: the velocity-limited time of a straight move (max over joints of |d_i| / V_i),
  // or the Euclidean length without weights. Shortcuts are kept when they make the path faster.
  auto cost = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    if (options.inv_velocity.size() == a.size()) {
      return (b - a).cwiseAbs().cwiseProduct(options.inv_velocity).maxCoeff();
    }
    return (b - a).norm();
  };
  // Greedy vertex reduction: from each kept vertex, jump to the farthest visible one.
  std::vector<Eigen::VectorXd> reduced{path.front()};
  size_t i = 0;
  while (i + 1 < path.size()) {
    size_t j = path.size() - 1;
    while (j > i + 1 && !checker.MotionFree(path[i], path[j], step, true)) --j;
    reduced.push_back(path[j]);
    i = j;
  }
  path = std::move(reduced);
  // Random partial shortcuts between points on two different edges, until `max_failures` tries
  // in a row bring nothing.
  std::mt19937_64 gen(options.seed);
  int failures = 0;
  for (int it = 0; it < options.iterations && path.size() > 2 && failures < options.max_failures;
       ++it) {
    if (stop && stop()) break;
    const int n = static_cast<int>(path.size());
    std::uniform_int_distribution<int> edge(0, n - 2);
    int a = edge(gen), b = edge(gen);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double sa = u(gen), sb = u(gen);
    if (a == b) {
      ++failures;
      continue;
    }
    if (a > b) std::swap(a, b);
    const Eigen::VectorXd pa = path[a] + sa * (path[a + 1] - path[a]);
    const Eigen::VectorXd pb = path[b] + sb * (path[b + 1] - path[b]);
    double old_cost = cost(pa, path[a + 1]) + cost(path[b], pb);
    for (int k = a + 1; k < b; ++k) old_cost += cost(path[k], path[k + 1]);
    if (cost(pa, pb) >= old_cost - 1e-6 || !checker.MotionFree(pa, pb, step, true)) {
      ++failures;
      continue;
    }
    failures = 0;
    std::vector<Eigen::VectorXd> next(path.begin(), path.begin() + a + 1);
    if ((pa - path[a]).norm() > 1e-9) next.push_back(pa);
    if ((pb - path[b + 1]).norm() > 1e-9) next.push_back(pb);
    next.insert(next.end(), path.begin() + b + 1, path.end());
    path = std::move(next);
  }
  // Pull every interior waypoint towards the midpoint of its neighbours (halving the step when
  // an edge would collide): removes the detours random shortcuts leave at corners.
  for (int round = 0; round < options.pull_rounds && path.size() > 2; ++round) {
    bool moved = false;
    for (size_t k = 1; k + 1 < path.size(); ++k) {
      if (stop && stop()) return path;
      const Eigen::VectorXd target = 0.5 * (path[k - 1] + path[k + 1]);
      for (double f : {1.0, 0.5, 0.25}) {
        const Eigen::VectorXd q = path[k] + f * (target - path[k]);
        if (cost(path[k - 1], q) + cost(q, path[k + 1]) >=
            cost(path[k - 1], path[k]) + cost(path[k], path[k + 1]) - 1e-6) {
          break;
        }
        if (checker.MotionFree(path[k - 1], q, step, false) &&
            checker.MotionFree(q, path[k + 1], step, true)) {
          path[k] = q;
          moved = true;
          break;
        }
      }
    }
    if (!moved) break;
  }
  // Drop waypoints that became colinear or redundant.
  std::vector<Eigen::VectorXd> out{path.front()};
  for (size_t k = 1; k + 1 < path.size(); ++k) {
    if (checker.MotionFree(out.back(), path[k + 1], step, true)) continue;
    out.push_back(path[k]);
  }
  out.push_back(path.back());
  return out;
}

FreeSpaceResult PlanFreeSpace(StateChecker& search, StateChecker& exact,
                              const FreeSpaceRequest& request) {
  QuietOmpl();
  FreeSpaceResult result;
  const auto t0 = Clock::now();
  if (request.try_direct &&
      search.MotionFree(request.start, request.goal, request.validation_step, true) &&
      (&search == &exact ||
       exact.MotionFree(request.start, request.goal, request.validation_step, true))) {
    result.status = FreeSpaceResult::Status::kSolved;
    result.path = {request.start, request.goal};
    result.search_s = Since(t0);
    return result;
  }
  // Search at the coarse step; if the result does not hold at the validation step, search
  // again at the validation step (then every tree edge is already checked finely).
  const double steps[] = {request.search_step,
                          std::max(request.validation_step, request.search_step / 4),
                          request.validation_step};
  for (double step : steps) {
    const auto ts = Clock::now();
    std::vector<Eigen::VectorXd> raw = Search(search, request, step, t0, &result);
    result.search_s += Since(ts);
    if (raw.empty()) return result;
    // Shortcut at the search step (cheap), then check the result once at the validation step;
    // if a shortcut does not hold there, shortcut again at the validation step.
    auto tsimp = Clock::now();
    bool ok = false;
    std::vector<Eigen::VectorXd> path;
    for (double shortcut_step : {step, request.validation_step}) {
      ShortcutOptions shortcut;
      shortcut.iterations = request.shortcut_iterations;
      shortcut.max_failures = request.shortcut_max_failures;
      shortcut.seed = request.seed;
      shortcut.inv_velocity = request.inv_velocity;
      path = ShortcutPath(search, raw, shortcut_step, shortcut, request.stop);
      result.simplify_s += Since(tsimp);
      const auto tval = Clock::now();
      ok = AllEdgesFree(exact, path, request.validation_step) &&
           (&search == &exact || AllEdgesFree(search, path, request.validation_step));
      result.validate_s += Since(tval);
      if (ok || shortcut_step <= request.validation_step) break;
      tsimp = Clock::now();
    }
    if (ok) {
      result.status = FreeSpaceResult::Status::kSolved;
      result.path = std::move(path);
      return result;
    }
    if (step <= request.validation_step) break;
  }
  result.status = FreeSpaceResult::Status::kNoPath;
  result.reason = "no path held at the validation step";
  return result;
}

FreeSpaceResult PlanBaselineOmpl(StateChecker& checker, const FreeSpaceRequest& request) {
  QuietOmpl();
  FreeSpaceResult result;
  const int dof = static_cast<int>(request.start.size());
  const auto t0 = Clock::now();
  try {
    auto space = MakeSpace(request);
    og::SimpleSetup ss(space);
    ss.setStateValidityChecker(
        [&checker, dof](const ob::State* s) { return checker.IsFree(ToEigen(s, dof)); });
    ss.getSpaceInformation()->setStateValidityCheckingResolution(0.005);
    ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
    ob::ScopedState<> start(space), goal(space);
    FromEigen(request.start, start.get());
    FromEigen(request.goal, goal.get());
    ss.setStartAndGoalStates(start, goal);
    ss.setup();
    ob::PlannerTerminationCondition ptc(
        [&] { return (request.stop && request.stop()) || Since(t0) > request.timeout_s; });
    ob::PlannerStatus status = ss.solve(ptc);
    result.search_s = Since(t0);
    if (status != ob::PlannerStatus::EXACT_SOLUTION) {
      result.status = Since(t0) > request.timeout_s ? FreeSpaceResult::Status::kTimeout
                                                    : FreeSpaceResult::Status::kNoPath;
      result.reason = status.asString();
      return result;
    }
    const auto ts = Clock::now();
    ss.simplifySolution();
    result.simplify_s = Since(ts);
    result.path = PathStates(ss.getSolutionPath(), dof);
    result.status = FreeSpaceResult::Status::kSolved;
  } catch (const std::exception& e) {
    result.status = FreeSpaceResult::Status::kNoPath;
    result.reason = std::string("OMPL: ") + e.what();
  }
  return result;
}

}  // namespace cell::motion::internal
