#include "services/grasp/grpc/motion_reachability.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/status.h"
#include "services/grasp/grpc/convert.h"

namespace cell::grasp {
namespace {

namespace cpb = ::cell::common::v1;
namespace mpb = ::cell::motion::v1;

double Distance(const google::protobuf::RepeatedField<double>& a, const std::vector<double>& b) {
  if (static_cast<size_t>(a.size()) != b.size()) return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (int i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(sum);
}

/// The solution of `result` nearest to `seed` (the first, nearest the call's seed, when `seed`
/// is empty); -1 when there is none.
int Nearest(const mpb::IkResult& result, const std::vector<double>& seed) {
  if (result.outcome() != mpb::PLAN_OUTCOME_SUCCESS || result.solutions().empty()) return -1;
  if (seed.empty()) return 0;
  int best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (int s = 0; s < result.solutions_size(); ++s) {
    const double d = Distance(result.solutions(s).positions(), seed);
    if (d < best_distance) {
      best_distance = d;
      best = s;
    }
  }
  return best;
}

Reachability::Answer AnswerOf(const mpb::IkResult& result, int solution) {
  Reachability::Answer a;
  a.in_collision = result.outcome() == mpb::PLAN_OUTCOME_GOAL_IN_COLLISION;
  if (solution < 0) return a;
  const mpb::IkSolution& s = result.solutions(solution);
  a.reachable = true;
  a.positions.assign(s.positions().begin(), s.positions().end());
  a.manipulability = s.manipulability();
  return a;
}

double DistanceOf(const Reachability::Answer& a, const Reachability::Answer& b) {
  if (a.positions.size() != b.positions.size()) return std::numeric_limits<double>::infinity();
  double sum = 0;
  for (size_t i = 0; i < a.positions.size(); ++i) {
    sum += (a.positions[i] - b.positions[i]) * (a.positions[i] - b.positions[i]);
  }
  return std::sqrt(sum);
}

}  // namespace

MotionReachability::MotionReachability(
    mpb::MotionPlanner::StubInterface& stub, const MotionReachabilityOptions& options,
    const cpb::JointState& start, const mpb::PlanningScene& scene, const cpb::PointCloud* cloud,
    std::vector<uint32_t> fallback_ignore_labels, std::chrono::system_clock::time_point deadline)
    : stub_(stub),
      options_(options),
      start_(start),
      fallback_ignore_labels_(std::move(fallback_ignore_labels)),
      deadline_(deadline) {
  request_.set_group(options_.group);
  request_.set_tip_link(options_.tip_link);
  request_.set_max_solutions(std::max<uint32_t>(1, options_.max_solutions));
  request_.set_restarts(options_.restarts);
  *request_.mutable_scene() = scene;
  if (cloud != nullptr && cloud->num_points() > 0) {
    mpb::Occupancy* occupancy = request_.mutable_scene()->mutable_occupancy();
    *occupancy->mutable_cloud() = *cloud;
    if (occupancy->cloud().frame().empty()) occupancy->mutable_cloud()->set_frame("base");
    occupancy->set_resolution(options_.occupancy_resolution);
  }
}

absl::StatusOr<mpb::ComputeIkResponse> MotionReachability::Call(
    const std::vector<const Query*>& targets, const std::vector<uint32_t>& ignore_labels,
    const std::vector<std::string>& group_names, const std::vector<double>& seed) {
  mpb::ComputeIkRequest& request = request_;
  *request.mutable_seed() = start_;
  for (size_t j = 0; j < seed.size() && j < group_names.size(); ++j) {
    cpb::JointState* s = request.mutable_seed();
    const auto at = std::find(s->names().begin(), s->names().end(), group_names[j]);
    if (at == s->names().end()) {
      s->add_names(group_names[j]);
      s->add_positions(seed[j]);
    } else {
      s->set_positions(static_cast<int>(at - s->names().begin()), seed[j]);
    }
  }
  request.mutable_seed()->clear_velocities();
  request.clear_targets();
  for (const Query* q : targets) {
    mpb::IkTarget* target = request.add_targets();
    PoseToProto(q->X_B_T, target->mutable_x_base_tip());
    target->set_gripper_width(std::max(0.0, q->open_width));
  }
  if (request.scene().has_occupancy()) {
    mpb::Occupancy* occupancy = request.mutable_scene()->mutable_occupancy();
    occupancy->clear_ignore_labels();
    for (uint32_t label : ignore_labels) occupancy->add_ignore_labels(label);
  }

  if (std::chrono::system_clock::now() >= deadline_) {
    return absl::DeadlineExceededError(
        "reachability: the call's deadline passed before the IK through the motion service");
  }
  grpc::ClientContext context;
  context.set_deadline(deadline_);
  mpb::ComputeIkResponse response;
  ++calls_;
  const grpc::Status status = stub_.ComputeIk(&context, request, &response);
  if (!status.ok()) {
    const std::string detail = status.error_message();
    switch (status.error_code()) {
      case grpc::StatusCode::UNAVAILABLE:
        return absl::UnavailableError(
            absl::StrCat("motion service at ", options_.motion_address,
                         " did not answer ComputeIk (reachability): ", detail));
      case grpc::StatusCode::DEADLINE_EXCEEDED:
        return absl::DeadlineExceededError(
            absl::StrCat("reachability: the call's deadline passed during ComputeIk at ",
                         options_.motion_address));
      default:
        return absl::Status(common::FromGrpcStatus(status).code(),
                            absl::StrCat("motion service: ", detail));
    }
  }
  if (response.results_size() != static_cast<int>(targets.size())) {
    return absl::InternalError(absl::StrCat("motion service answered ", response.results_size(),
                                            " IK results for ", targets.size(), " targets"));
  }
  return response;
}

absl::StatusOr<std::vector<Reachability::Answer>> MotionReachability::Solve(
    const std::vector<Query>& queries) {
  std::vector<Answer> answers(queries.size());
  if (queries.empty()) return answers;
  std::set<uint32_t> labels;
  for (const Query& q : queries) {
    if (q.cloud_label != 0) labels.insert(q.cloud_label);
  }
  if (labels.empty()) labels.insert(fallback_ignore_labels_.begin(), fallback_ignore_labels_.end());
  const std::vector<uint32_t> ignore(labels.begin(), labels.end());

  std::vector<const Query*> all;
  for (size_t i = 0; i < queries.size(); ++i) {
    const int from = queries[i].seed_from;
    if (from >= static_cast<int>(i)) {
      return absl::InternalError(absl::StrCat("reachability query ", i, " is seeded from query ",
                                              from, ", which is not an earlier one"));
    }
    all.push_back(&queries[i]);
  }
  CELL_ASSIGN_OR_RETURN(const mpb::ComputeIkResponse first, Call(all, ignore, {}, {}));
  const std::vector<std::string> names(first.joint_names().begin(), first.joint_names().end());

  int reseeds = 0;
  for (size_t i = 0; i < queries.size(); ++i) {
    const int from = queries[i].seed_from;
    const mpb::IkResult& result = first.results(static_cast<int>(i));
    if (from < 0) {
      answers[i] = AnswerOf(result, Nearest(result, {}));
      continue;
    }
    const Answer& seed = answers[from];
    answers[i] = AnswerOf(result, Nearest(result, seed.positions));
    if (!seed.reachable) continue;
    const bool jumped =
        !answers[i].reachable || DistanceOf(answers[i], seed) > options_.max_branch_distance;
    if (!jumped || reseeds >= options_.max_reseed_calls) continue;
    // Solve again from the seed query's solution (its own call: ComputeIk has one seed).
    ++reseeds;
    CELL_ASSIGN_OR_RETURN(const mpb::ComputeIkResponse again,
                          Call({&queries[i]}, ignore, names, seed.positions));
    const Answer retry = AnswerOf(again.results(0), Nearest(again.results(0), seed.positions));
    if (retry.reachable &&
        (!answers[i].reachable || DistanceOf(retry, seed) < DistanceOf(answers[i], seed))) {
      answers[i] = retry;
    } else if (!answers[i].reachable) {
      answers[i].in_collision = answers[i].in_collision || retry.in_collision;
    }
  }
  return answers;
}

}  // namespace cell::grasp
