#include "algorithms/intrinsic/model.hpp"

#include <algorithm>
#include <cmath>

#include "algorithms/nn_views.hpp"
#include "engine/error.hpp"
#include "engine/nn/threads.hpp"
#include "algorithms/actor_critic.hpp"

namespace curio {

std::vector<ConfigKey> intrinsic_keys() {
  return {
      config_enum("intrinsic.model", "forward", {"forward", "rnd"},
                  "intrinsic reward: forward = forward-dynamics prediction error of (s, a) -> s' (Burda et al. 2018), "
                  "rnd = random network distillation on s' (state only)"),
      config_int_list("intrinsic.hidden", {128, 128}, 1, 65536, "hidden widths of the trained model (RND's predictor adds one more)"),
      config_real("intrinsic.lr", 1e-3, 0.0, 1.0, "Adam learning rate of the model"),
      config_enum("intrinsic.features", "state", {"state", "random"},
                  "forward model target: state = the normalised next state, random = random features of it (a fixed random MLP)"),
      config_int("intrinsic.feature_dim", 64, 1, 65536, "outputs of the random feature network (random features, RND target)"),
      config_int_list("intrinsic.feature_hidden", {256}, 1, 65536, "hidden widths of the random feature network"),
      config_bool("intrinsic.obs_norm", true, "whiten the model's inputs with running mean / variance of the behaviour states"),
      config_real("intrinsic.obs_clip", 5.0, 0.0, 1e6, "clip of the whitened inputs to [-c, c]"),
      config_bool("intrinsic.reward_norm", true, "divide the reward by the running std of the per-transition reward"),
      config_real("intrinsic.reward_clip", 5.0, 0.0, 1e6, "clip of the normalised reward to [0, c]; 0 = no clip"),
  };
}

namespace {

nn::IntrinsicSpec spec_of(const Settings& s, const TaskInfo& task) {
  nn::IntrinsicSpec p;
  p.kind = s.get_string("intrinsic.model") == "rnd" ? nn::IntrinsicKind::kRnd : nn::IntrinsicKind::kForward;
  p.obs_dim = task.obs_dim;
  p.act_dim = task.act_dim;
  p.hidden.clear();
  for (auto w : s.get_int_list("intrinsic.hidden")) p.hidden.push_back(static_cast<int>(w));
  if (p.hidden.empty()) throw Error("configuration: intrinsic.hidden must list at least one width");
  p.random_features = s.get_string("intrinsic.features") == "random";
  p.feature_dim = static_cast<int>(s.get_int("intrinsic.feature_dim"));
  p.feature_hidden.clear();
  for (auto w : s.get_int_list("intrinsic.feature_hidden")) p.feature_hidden.push_back(static_cast<int>(w));
  return p;
}

}  // namespace

IntrinsicModel::IntrinsicModel(const Settings& s, const TaskInfo& task, int batch_size, int n_shards, std::uint64_t seed,
                               double reward_decay)
    : spec_(spec_of(s, task)),
      batch_size_(batch_size),
      obs_norm_(s.get_bool("intrinsic.obs_norm")),
      obs_clip_(s.get_real("intrinsic.obs_clip")),
      reward_norm_(s.get_bool("intrinsic.reward_norm")),
      reward_clip_(s.get_real("intrinsic.reward_clip")),
      reward_decay_(reward_decay),
      nets_(spec_, seed),
      adam_(nets_.model.params().size()),
      obs_rms_(task.obs_dim),
      reward_rms_(1),
      obs_(nn::Matrix<float>::Zero(task.obs_dim, batch_size)),
      act_(nn::Matrix<float>::Zero(task.act_dim, batch_size)),
      next_obs_(nn::Matrix<float>::Zero(task.obs_dim, batch_size)),
      z_(nn::Matrix<float>::Zero(1, batch_size)),
      grad_(nn::Vector<float>::Zero(nets_.model.params().size())),
      shift_(static_cast<size_t>(task.obs_dim), 0.f),
      scale_(static_cast<size_t>(task.obs_dim), 1.f) {
  adam_cfg_.lr = s.get_real("intrinsic.lr");
  // shard k covers columns [k B / n, (k + 1) B / n), as the actor-critic updates cut them
  n_shards = std::max(1, std::min(n_shards, batch_size));
  for (int k = 0; k < n_shards; ++k) {
    const int c0 = static_cast<int>(static_cast<long>(k) * batch_size / n_shards);
    const int c1 = static_cast<int>(static_cast<long>(k + 1) * batch_size / n_shards);
    shards_.push_back({c0, c1 - c0, nn::IntrinsicCache<float>(spec_, c1 - c0),
                       nn::Vector<float>::Zero(nets_.model.params().size()), 0.0});
  }
}

void IntrinsicModel::observe(std::span<const float> obs, int n) { obs_rms_.add(obs.data(), n, spec_.obs_dim); }

void IntrinsicModel::normalise(const float* rows, int dim, nn::Matrix<float>& out) const {
  const int n = static_cast<int>(out.cols());
  const auto clip = static_cast<float>(obs_clip_);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < dim; ++i) {
      const float x = (rows[static_cast<size_t>(j) * dim + i] - shift_[i]) * scale_[i];
      out(i, j) = obs_norm_ ? std::clamp(x, -clip, clip) : x;
    }
}

void IntrinsicModel::rewards(const MiniBatch& b, float* out) {
  // the inputs, whitened with the current statistics
  for (int i = 0; i < spec_.obs_dim; ++i) {
    shift_[i] = obs_norm_ ? static_cast<float>(obs_rms_.mean(i)) : 0.f;
    scale_[i] = obs_norm_ ? static_cast<float>(1.0 / std::sqrt(obs_rms_.var(i) + 1e-8)) : 1.f;
  }
  normalise(b.obs.data(), spec_.obs_dim, obs_);
  act_ = col_view(b.action.data(), spec_.act_dim, b.batch_size);
  normalise(b.next_obs.data(), spec_.obs_dim, next_obs_);
  // z per transition from the current model (a unit per shard), then its running scale
  const auto cols = [](const nn::Matrix<float>& m, int c0, int n) {
    return nn::ConstMatView<float>(m.data() + static_cast<nn::Index>(c0) * m.rows(), m.rows(), n,
                                   Eigen::OuterStride<>(m.rows()));
  };
  nn::parallel_units(static_cast<int>(shards_.size()), [&](int k) {
    Shard& sh = shards_[static_cast<size_t>(k)];
    sh.loss = nn::intrinsic_forward(spec_, nets_, cols(obs_, sh.col0, sh.cols), cols(act_, sh.col0, sh.cols),
                                    cols(next_obs_, sh.col0, sh.cols), sh.cache);
  });
  loss_ = 0;
  for (const Shard& sh : shards_) {
    // each shard's loss and gradient are per its own columns: weigh them by its share of the batch
    loss_ += sh.loss * sh.cols / b.batch_size;
    z_.middleCols(sh.col0, sh.cols) = sh.cache.z;
  }
  reward_rms_.add(z_.data(), b.batch_size, 1, reward_decay_);
  const double inv_std = reward_norm_ ? 1.0 / (std::sqrt(reward_rms_.var(0)) + 1e-8) : 1.0;
  double raw = 0, scaled = 0;
  for (int j = 0; j < b.batch_size; ++j) {
    const double z = z_(0, j);
    double zs = z * inv_std;
    if (reward_clip_ > 0) zs = std::min(zs, reward_clip_);
    out[j] = static_cast<float>(zs);
    raw += z;
    scaled += out[j];
  }
  raw_mean_ = raw / b.batch_size;
  scaled_mean_ = scaled / b.batch_size;
}

void IntrinsicModel::train() {
  // each shard's gradient of its own mean loss, then their batch-weighted sum, then Adam
  nn::parallel_units(static_cast<int>(shards_.size()), [&](int k) {
    Shard& sh = shards_[static_cast<size_t>(k)];
    nn::intrinsic_backward(nets_, sh.cache, sh.grad.data());
  });
  const nn::AdamStep<float> step = nn::adam_begin(adam_cfg_, adam_);
  const float inv_batch = 1.f / static_cast<float>(batch_size_);
  nn::parallel_ranges(grad_.size(), nn::detail::kGrain, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      float sum = 0;
      for (const Shard& sh : shards_) sum += sh.grad[i] * static_cast<float>(sh.cols);
      grad_[i] = sum * inv_batch;
    }
    nn::adam_update(step, nets_.model.params().data(), grad_.data(), adam_.m.data(), adam_.v.data(), b, e);
  });
}

void IntrinsicModel::visit(const StateVisitor& v) {
  const auto tensor = [&](const std::string& name, nn::TensorRef<float> t) {
    if (v.tensor) v.tensor(name, t.data, t.rows, t.cols);
  };
  nets_.model.visit([&](const std::string& t, nn::TensorRef<float> r) { tensor("intrinsic/model/" + t, r); });
  if (spec_.has_features())
    nets_.features.visit([&](const std::string& t, nn::TensorRef<float> r) { tensor("intrinsic/features/" + t, r); });
  adam_.visit("intrinsic/model_adam/", tensor, [&](const std::string& name, std::int64_t& c) {
    if (v.counter) v.counter(name, c);
  });
  if (v.stats) {
    v.stats("intrinsic/obs_rms", obs_rms_.data().data(), static_cast<std::int64_t>(obs_rms_.data().size()));
    v.stats("intrinsic/reward_rms", reward_rms_.data().data(), static_cast<std::int64_t>(reward_rms_.data().size()));
  }
}

}  // namespace curio
