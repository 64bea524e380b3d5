#include "uavcov/agent_core.h"

#include <stdexcept>

namespace uavcov {

AgentCore::AgentCore(const Grid& g, int id, std::unique_ptr<Policy> untrained)
    : grid_(&g), id_(id), untrained_(g, id, std::move(untrained)), flying_(&untrained_),
      best_T_(std::numeric_limits<double>::infinity()) {}

void AgentCore::set_learner(std::unique_ptr<Learner> l) {
  learner_ = l.get();
  snapshot_due_ = flying_best_ = false;
  best_T_ = std::numeric_limits<double>::infinity();
  best_.reset();
  mcq_ = dynamic_cast<McqLearner*>(learner_);
  learning_ = learner_ ? std::make_unique<Brain>(*grid_, id_, std::move(l)) : nullptr;
  flying_ = &untrained_;
}

void AgentCore::start(int episode, EpisodeMode mode, const std::vector<Vec2>& starts, const std::vector<char>& alive) {
  if (mode != EpisodeMode::Untrained && learner_ == nullptr)
    throw std::logic_error("a learning or greedy episode for agent " + std::to_string(id_) + ", which has no learner");
  settle();
  if (flying_best_) {  // the learner's own table back
    learner_->swap_table(*best_);
    flying_best_ = false;
  }
  mode_ = mode;
  flying_ = mode == EpisodeMode::Untrained ? &untrained_ : learning_.get();
  if (learner_ != nullptr) learner_->set_training(mode == EpisodeMode::Learning);
  if (mode == EpisodeMode::GreedyBest && best_ != nullptr) {
    learner_->swap_table(*best_);
    flying_best_ = true;
  }
  flying_->reset(grid_->nearest(starts[static_cast<std::size_t>(id_)]), episode, starts, alive);
}

Decision AgentCore::decide(const DecisionRequest& r) {
  if (mcq_ != nullptr && flying_ == learning_.get())
    mcq_->commit_before_tick(r.tick);
  else
    flying_->policy().commit();
  return flying_->decide(r);
}

void AgentCore::learn(double R, double T, int ticks, const std::vector<int>& neighbours) {
  EpisodeEnd e;
  e.R = R;
  e.T = T;
  e.ticks = ticks;
  e.neighbours = neighbours.data();
  e.neighbour_count = static_cast<int>(neighbours.size());
  Policy& p = flying_->policy();
  p.commit();
  p.end_episode(e);
  learned_ += mode_ == EpisodeMode::Learning;
  if (keep_best_ && mode_ == EpisodeMode::Greedy && T < best_T_) {
    best_T_ = T;
    snapshot_due_ = true;
  }
}

void AgentCore::settle() {
  if (learner_ != nullptr) learner_->commit();
  untrained_.policy().commit();
  if (snapshot_due_) {
    best_ = std::make_unique<QTable>(learner_->table());
    snapshot_due_ = false;
  }
}

std::size_t AgentCore::entries() const { return learner_ != nullptr ? learner_->table().size() : 0; }

std::uint64_t AgentCore::checksum() const {
  if (mcq_ != nullptr) return mcq_->checksum_with_pending();
  return learner_ != nullptr ? table_checksum(learner_->table()) : 0;
}

}  // namespace uavcov
