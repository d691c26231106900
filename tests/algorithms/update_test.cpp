// Full SAC and TD3 updates: their gradients against finite differences of their own losses
// (double, learning rates 0), bit-identical results for 1, 2, 3 and 4 threads, shard-count
// consistency, state listing, and that a fixed batch is fitted.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "algorithms/sac/update.hpp"
#include "algorithms/td3/update.hpp"
#include "engine/nn/threads.hpp"
#include "engine/nn/nn_test_util.hpp"

using namespace curio;
using namespace curio::nn;
using namespace curio::nn::test;

namespace {

template <class S>
struct Data {
  Matrix<S> obs, actions, rewards, next_obs, dones, noise_next, noise_pi;
  Data(int obs_dim, int act_dim, int batch, std::uint64_t seed)
      : obs(random_matrix<S>(obs_dim, batch, seed)),
        actions(random_matrix<S>(act_dim, batch, seed + 1)),
        rewards(random_matrix<S>(1, batch, seed + 2)),
        next_obs(random_matrix<S>(obs_dim, batch, seed + 3)),
        dones(Matrix<S>::Zero(1, batch)),
        noise_next(normal_matrix<S>(act_dim, batch, seed + 4)),
        noise_pi(normal_matrix<S>(act_dim, batch, seed + 5)) {
    for (int j = 0; j < batch; j += 5) dones(0, j) = 1;
  }
  SacBatch<S> sac() const {
    return {view(obs), view(actions), view(rewards), view(next_obs), view(dones), view(noise_next), view(noise_pi)};
  }
  Td3Batch<S> td3() const { return {view(obs), view(actions), view(rewards), view(next_obs), view(dones), view(noise_next)}; }
};

SacParams small_sac(int n_shards) {
  SacParams p;
  p.obs_dim = 3;
  p.act_dim = 2;
  p.hidden = {8, 7};
  p.layer_norm = true;
  p.batch_size = 6;
  p.n_shards = n_shards;
  p.action_low = {-2.0, 0.0};
  p.action_high = {2.0, 1.0};
  return p;
}

// all state, by name, as doubles
template <class St>
std::map<std::string, std::vector<double>> dump(St& st) {
  std::map<std::string, std::vector<double>> out;
  st.visit(
      [&](const std::string& n, auto t) {
        out[n].assign(t.data, t.data + t.rows * t.cols);
      },
      [&](const std::string& n, std::int64_t& v) { out[n] = {static_cast<double>(v)}; });
  return out;
}

template <class St>
std::vector<unsigned char> bytes(St& st) {
  std::vector<unsigned char> b;
  st.visit(
      [&](const std::string&, auto t) {
        const auto* p = reinterpret_cast<const unsigned char*>(t.data);
        b.insert(b.end(), p, p + sizeof(*t.data) * static_cast<size_t>(t.rows * t.cols));
      },
      [&](const std::string&, std::int64_t& v) {
        const auto* p = reinterpret_cast<const unsigned char*>(&v);
        b.insert(b.end(), p, p + sizeof(v));
      });
  return b;
}

}  // namespace

TEST_CASE("SAC update: critic, actor and temperature gradients match finite differences (double)") {
  SacParams p = small_sac(2);
  p.q_lr = 0;
  p.policy_lr = 0;
  p.tau = 0;
  const Data<double> data(p.obs_dim, p.act_dim, p.batch_size, 7);
  SacState<double> st = sac_init<double>(p, 3);
  st.log_alpha = -1.1;
  SacWorkspace<double> ws(p);
  SacMetrics m;
  sac_update(p, st, ws, data.sac(), m);
  REQUIRE(m.actor_updated);
  const SacState<double> st0 = st;
  // with zero learning rates and tau nothing moved
  const auto metric = [&](double SacMetrics::*field) {
    return [&, field] {
      SacMetrics mm;
      SacState<double> s = st;
      sac_update(p, s, ws, data.sac(), mm);
      return mm.*field;
    };
  };
  check_gradient("qf1", st.qf1.params().data(), st.qf1.params().size(), Vector<double>(ws.grad_qf[0]).data(),
                 metric(&SacMetrics::qf1_loss));
  sac_update(p, st, ws, data.sac(), m);
  check_gradient("qf2", st.qf2.params().data(), st.qf2.params().size(), Vector<double>(ws.grad_qf[1]).data(),
                 metric(&SacMetrics::qf2_loss));
  sac_update(p, st, ws, data.sac(), m);
  check_gradient("actor", st.actor.params().data(), st.actor.params().size(), Vector<double>(ws.grad_actor).data(),
                 metric(&SacMetrics::actor_loss));
  sac_update(p, st, ws, data.sac(), m);
  const double g_alpha = ws.grad_log_alpha;
  check_gradient("log_alpha", &st.log_alpha, 1, &g_alpha, metric(&SacMetrics::alpha_loss));
  CHECK(st.qf1.params() == st0.qf1.params());
  CHECK(st.actor.params() == st0.actor.params());
}

TEST_CASE("CAE explorer: SAC's actor loss plus the KL leash (closed form and sample) matches finite differences (double)") {
  // the explorer of cae-sac is a SAC update whose actor loss adds (1/beta) KL(pi_phi || pi_theta)
  // through SacBatch::actor_extra; pi_theta is another actor, held fixed
  for (const bool sample : {false, true}) {
    CAPTURE(sample);
    SacParams p = small_sac(2);
    p.q_lr = 0;
    p.policy_lr = 0;
    p.tau = 0;
    const Data<double> data(p.obs_dim, p.act_dim, p.batch_size, 11);
    SacState<double> st = sac_init<double>(p, 3);
    const SacState<double> other = sac_init<double>(p, 9);
    SacWorkspace<double> ws(p);
    MlpCache<double> theta_mlp(other.actor.layout(), p.batch_size);
    mlp_forward(other.actor, view(data.obs), theta_mlp);
    std::vector<TanhGaussianCache<double>> theta;
    std::vector<Matrix<double>> kl;
    for (const auto& sh : ws.shards) {
      theta.emplace_back(p.act_dim, sh.cols);
      TanhGaussianCache<double> all(p.act_dim, p.batch_size);
      tanh_gaussian_stats(ws.squash, cview(theta_mlp.output()), all);
      theta.back().mean = all.mean.middleCols(sh.col0, sh.cols);
      theta.back().log_std = all.log_std.middleCols(sh.col0, sh.cols);
      theta.back().std = all.std.middleCols(sh.col0, sh.cols);
      kl.push_back(Matrix<double>::Zero(1, sh.cols));
    }
    const double inv_beta = 0.7;
    std::function<double(int, int, int, TanhGaussianCache<double>&)> leash = [&](int s, int, int,
                                                                                  TanhGaussianCache<double>& head) {
      const double coef = inv_beta / p.batch_size;
      if (sample)
        gaussian_log_ratio(head, theta[static_cast<size_t>(s)], coef, view(kl[static_cast<size_t>(s)]));
      else
        gaussian_kl(head, theta[static_cast<size_t>(s)], coef, false, view(kl[static_cast<size_t>(s)]));
      return kl[static_cast<size_t>(s)].sum() * coef;
    };
    SacBatch<double> b = data.sac();
    b.actor_extra = &leash;
    SacMetrics m;
    sac_update(p, st, ws, b, m);
    REQUIRE(m.actor_updated);
    CHECK(m.actor_extra != 0);
    const auto loss = [&] {
      SacMetrics mm;
      SacState<double> s = st;
      sac_update(p, s, ws, b, mm);
      return mm.actor_loss + mm.actor_extra;
    };
    check_gradient("explorer actor", st.actor.params().data(), st.actor.params().size(),
                   Vector<double>(ws.grad_actor).data(), loss);
    // the explorer's critics: SAC's TD loss on its reward (the update folds the leash at s' into it)
    sac_update(p, st, ws, b, m);
    const auto qloss = [&] {
      SacMetrics mm;
      SacState<double> s = st;
      sac_update(p, s, ws, b, mm);
      return mm.qf1_loss;
    };
    check_gradient("explorer qf1", st.qf1.params().data(), st.qf1.params().size(), Vector<double>(ws.grad_qf[0]).data(),
                   qloss);
  }
}

TEST_CASE("reward_hook: the TD target uses the rewritten rewards, per shard, at the kernel's own pi(.|s') (CAE's folded leash)") {
  // cae-sac's explorer critic target is z~ + gamma (1 - d) [min Q' - alpha log pi' - (1/beta) KL(s')]:
  // the leash's part is folded into the reward by the hook, from the kernel's head at s'. The same
  // update with that term subtracted from the rewards beforehand must give the same state.
  for (int n_shards : {1, 2, 3}) {
    CAPTURE(n_shards);
    SacParams p = small_sac(n_shards);
    const Data<double> data(p.obs_dim, p.act_dim, p.batch_size, 21);
    const SacState<double> init = sac_init<double>(p, 5);
    SacWorkspace<double> ws(p);
    // the term, from the actor at the start of the update (the critic step comes first)
    const double k = 0.3 * p.gamma;
    MlpCache<double> cache(init.actor.layout(), p.batch_size);
    mlp_forward(init.actor, view(data.next_obs), cache);
    TanhGaussianCache<double> next(p.act_dim, p.batch_size);
    tanh_gaussian_stats(ws.squash, cview(cache.output()), next);
    Data<double> folded = data;
    for (int c = 0; c < p.batch_size; ++c)
      folded.rewards(0, c) -= k * (1 - data.dones(0, c)) * next.mean.col(c).sum();
    SacState<double> a = init;
    SacMetrics ma;
    sac_update(p, a, ws, folded.sac(), ma);

    std::vector<int> seen(static_cast<size_t>(p.batch_size), 0);
    std::function<void(int, int, int, TanhGaussianCache<double>&, MatView<double>)> hook =
        [&](int, int col0, int cols, TanhGaussianCache<double>& head, MatView<double> r) {
          for (int c = 0; c < cols; ++c) {
            r(0, c) -= k * (1 - data.dones(0, col0 + c)) * head.mean.col(c).sum();
            ++seen[static_cast<size_t>(col0 + c)];
          }
        };
    SacBatch<double> hb = data.sac();
    hb.reward_hook = &hook;
    SacState<double> b = init;
    SacMetrics mb;
    sac_update(p, b, ws, hb, mb);
    for (int c = 0; c < p.batch_size; ++c) CHECK(seen[static_cast<size_t>(c)] == 1);  // every column once
    CHECK(mb.qf1_loss == doctest::Approx(ma.qf1_loss).epsilon(1e-12));
    const auto da = dump(a), db = dump(b);
    for (const auto& [name, va] : da) {
      CAPTURE(name);
      const auto& vb = db.at(name);
      REQUIRE(va.size() == vb.size());
      for (size_t i = 0; i < va.size(); ++i) CHECK(vb[i] == doctest::Approx(va[i]).epsilon(1e-12));
    }
    // and the term matters: without the hook the critics end elsewhere
    SacState<double> c0 = init;
    SacMetrics m0;
    sac_update(p, c0, ws, data.sac(), m0);
    CHECK(std::abs(m0.qf1_loss - mb.qf1_loss) > 1e-6);
  }
}
TEST_CASE("TD3 update: critic and actor gradients match finite differences (double)") {
  Td3Params p;
  p.obs_dim = 3;
  p.act_dim = 2;
  p.hidden = {8, 7};
  p.batch_size = 6;
  p.n_shards = 3;
  p.learning_rate = 0;
  p.tau = 0;
  p.policy_frequency = 1;
  const Data<double> data(p.obs_dim, p.act_dim, p.batch_size, 9);
  Td3State<double> st = td3_init<double>(p, 4);
  Td3Workspace<double> ws(p);
  Td3Metrics m;
  td3_update(p, st, ws, data.td3(), m);
  const auto metric = [&](double Td3Metrics::*field) {
    return [&, field] {
      Td3Metrics mm;
      Td3State<double> s = st;
      td3_update(p, s, ws, data.td3(), mm);
      return mm.*field;
    };
  };
  check_gradient("qf1", st.qf1.params().data(), st.qf1.params().size(), Vector<double>(ws.grad_qf[0]).data(),
                 metric(&Td3Metrics::qf1_loss));
  td3_update(p, st, ws, data.td3(), m);
  check_gradient("actor", st.actor.params().data(), st.actor.params().size(), Vector<double>(ws.grad_actor).data(),
                 metric(&Td3Metrics::actor_loss));
}

TEST_CASE("SAC and TD3 updates are bit-identical for 1, 2, 3 and 4 threads") {
  // four shards (units on any thread) and one shard (SAC's two-lane dataflow), with the actor on
  // every second update so that both kinds of update occur
  for (int n_shards : {4, 1}) {
    CAPTURE(n_shards);
    SacParams p;
    p.obs_dim = 17;
    p.act_dim = 6;
    p.hidden = {64, 48};
    p.batch_size = 64;
    p.n_shards = n_shards;
    p.policy_frequency = n_shards == 1 ? 2 : 1;
    Td3Params q;
    q.obs_dim = 17;
    q.act_dim = 6;
    q.hidden = {64, 48};
    q.batch_size = 64;
    q.n_shards = n_shards;
    std::vector<Data<float>> batches;
    for (int k = 0; k < 4; ++k) batches.emplace_back(17, 6, 64, 100 + 10 * k);
    std::vector<unsigned char> sac_ref, td3_ref;
    SacMetrics sac_m_ref;
    for (int n_threads : {1, 2, 3, 4}) {
      CAPTURE(n_threads);
      set_threads(n_threads);
      SacState<float> st = sac_init<float>(p, 1);
      SacWorkspace<float> ws(p);
      SacMetrics m;
      for (int u = 0; u < 6; ++u) sac_update(p, st, ws, batches[u % 4].sac(), m);
      Td3State<float> tt = td3_init<float>(q, 1);
      Td3Workspace<float> tw(q);
      Td3Metrics tm;
      for (int u = 0; u < 6; ++u) td3_update(q, tt, tw, batches[u % 4].td3(), tm);
      if (n_threads == 1) {
        sac_ref = bytes(st);
        td3_ref = bytes(tt);
        sac_m_ref = m;
      } else {
        CHECK(bytes(st) == sac_ref);
        CHECK(bytes(tt) == td3_ref);
        CHECK(m.qf1_loss == sac_m_ref.qf1_loss);
        CHECK(m.actor_loss == sac_m_ref.actor_loss);
      }
    }
    set_threads(1);
  }
}

TEST_CASE("SAC: noise drawn by the update (noise_rng) equals the same noise passed in, on 1 and 2 threads") {
  for (int n_shards : {1, 2}) {
    CAPTURE(n_shards);
    SacParams p = small_sac(n_shards);
    const Data<float> data(p.obs_dim, p.act_dim, p.batch_size, 31);
    std::vector<unsigned char> ref;
    for (int n_threads : {1, 2}) {
      CAPTURE(n_threads);
      set_threads(n_threads);
      // passed in: drawn here in the documented order (per sample, per dimension: a' then a)
      SacState<float> a = sac_init<float>(p, 4);
      SacWorkspace<float> wa(p);
      Matrix<float> nn_next(p.act_dim, p.batch_size), nn_pi(p.act_dim, p.batch_size);
      Rng ra(9, StreamPurpose::kLearner, 0);
      SacMetrics m;
      for (int u = 0; u < 3; ++u) {
        for (int j = 0; j < p.batch_size; ++j)
          for (int i = 0; i < p.act_dim; ++i) {
            nn_next(i, j) = static_cast<float>(ra.normal());
            nn_pi(i, j) = static_cast<float>(ra.normal());
          }
        const SacBatch<float> b{view(data.obs),     view(data.actions), view(data.rewards), view(data.next_obs),
                                view(data.dones),   cview(nn_next),     cview(nn_pi)};
        sac_update(p, a, wa, b, m);
      }
      // drawn by the update from an equal stream
      SacState<float> c = sac_init<float>(p, 4);
      SacWorkspace<float> wc(p);
      Rng rc(9, StreamPurpose::kLearner, 0);
      for (int u = 0; u < 3; ++u) {
        SacBatch<float> b = data.sac();
        b.noise_rng = &rc;
        sac_update(p, c, wc, b, m);
      }
      CHECK(bytes(a) == bytes(c));
      CHECK(ra.state() == rc.state());
      if (n_threads == 1)
        ref = bytes(c);
      else
        CHECK(bytes(c) == ref);
    }
    set_threads(1);
  }
}

TEST_CASE("the shard count changes results only by rounding") {
  SacParams p1 = small_sac(1), p3 = small_sac(3);
  const Data<double> data(p1.obs_dim, p1.act_dim, p1.batch_size, 21);
  SacState<double> a = sac_init<double>(p1, 2), b = sac_init<double>(p3, 2);
  SacWorkspace<double> wa(p1), wb(p3);
  SacMetrics ma, mb;
  for (int u = 0; u < 3; ++u) {
    sac_update(p1, a, wa, data.sac(), ma);
    sac_update(p3, b, wb, data.sac(), mb);
  }
  CHECK(ma.qf1_loss == doctest::Approx(mb.qf1_loss).epsilon(1e-12));
  CHECK(ma.actor_loss == doctest::Approx(mb.actor_loss).epsilon(1e-12));
  CHECK((a.actor.params() - b.actor.params()).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("SAC state lists every field; init copies targets; a fixed batch is fitted") {
  SacParams p = small_sac(2);
  p.layer_norm = false;
  SacState<float> st = sac_init<float>(p, 5);
  CHECK(st.qf1_target.params() == st.qf1.params());
  CHECK(st.qf1.params() != st.qf2.params());
  CHECK(st.log_alpha == doctest::Approx(std::log(0.2)));
  const auto d = dump(st);
  for (const char* name : {"actor/W0", "actor/b2", "qf1/W0", "qf2_target/W2", "actor_adam/m", "qf1_adam/v",
                           "qf2_adam/step", "log_alpha", "alpha_adam/m", "n_updates"})
    CHECK_MESSAGE(d.count(name) == 1, name);
  CHECK(d.at("actor/W2").size() == static_cast<size_t>(4 * 7));
  // the TD loss on one fixed batch falls, the step counters advance
  const Data<float> data(p.obs_dim, p.act_dim, p.batch_size, 8);
  SacWorkspace<float> ws(p);
  SacMetrics m;
  sac_update(p, st, ws, data.sac(), m);
  const double first = m.qf1_loss;
  for (int u = 0; u < 300; ++u) sac_update(p, st, ws, data.sac(), m);
  CHECK(m.qf1_loss < 0.5 * first);
  CHECK(st.n_updates == 301);
  CHECK(st.qf1_adam.step == 301);
  CHECK(st.actor_adam.step == 301);
  CHECK(std::isfinite(m.alpha_loss));
  CHECK(st.qf1_target.params() != st.qf1.params());
  // TD3 delays its actor
  Td3Params q;
  q.obs_dim = 3;
  q.act_dim = 2;
  q.hidden = {8};
  q.batch_size = 6;
  Td3State<float> tt = td3_init<float>(q, 5);
  Td3Workspace<float> tw(q);
  Td3Metrics tm;
  for (int u = 0; u < 5; ++u) td3_update(q, tt, tw, data.td3(), tm);
  CHECK(tt.actor_adam.step == 3);
  CHECK(tt.qf1_adam.step == 5);
}
