// The algorithm registry and the agents it builds: keys and defaults, state completeness through
// the typed visitor, the identities that tie the baselines to SAC, and the intrinsic model's
// basic promises (a trained transition's reward falls; a novel state's stays higher).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "algorithms/intrinsic/model.hpp"
#include "algorithms/registry.hpp"
#include "engine/error.hpp"

using namespace curio;

namespace {

TaskInfo small_task(int obs_dim = 5, int act_dim = 2) {
  TaskInfo t;
  t.id = "test";
  t.obs_dim = obs_dim;
  t.act_dim = act_dim;
  t.act_low.assign(static_cast<size_t>(act_dim), -2.f);
  t.act_high.assign(static_cast<size_t>(act_dim), 1.f);
  return t;
}

AgentConfig small_config(const std::string& algo) {
  AgentConfig c;
  c.algo = algo;
  c.hidden = {16, 16};
  c.batch_size = 24;
  c.settings.set("intrinsic.hidden", std::vector<std::int64_t>{16});
  c.settings.set("intrinsic.feature_hidden", std::vector<std::int64_t>{8});
  c.settings.set("intrinsic.feature_dim", std::int64_t{6});
  return c;
}

MiniBatch random_batch(const TaskInfo& t, int batch, std::uint64_t seed) {
  MiniBatch b;
  b.resize(batch, t.obs_dim, t.act_dim);
  Rng rng(seed, StreamPurpose::kLearner, 9);
  for (float& x : b.obs) x = static_cast<float>(rng.normal());
  for (float& x : b.action) x = static_cast<float>(rng.uniform(-1, 1));
  for (float& x : b.reward) x = static_cast<float>(rng.normal());
  for (float& x : b.next_obs) x = static_cast<float>(rng.normal());
  for (float& x : b.done) x = rng.uniform() < 0.1 ? 1.f : 0.f;
  return b;
}

double metric_value(const Agent& a, const std::string& name) {
  for (const Metric& m : a.metrics())
    if (name == m.name) return m.value;
  return std::nan("");
}

// every value of the agent's state, in visit order, as bytes
std::vector<unsigned char> state_bytes(Agent& a) {
  std::vector<unsigned char> out;
  const auto put = [&](const void* p, size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    out.insert(out.end(), c, c + n);
  };
  a.visit({.tensor = [&](const std::string&, float* d, std::int64_t r, std::int64_t c) { put(d, sizeof(float) * r * c); },
           .counter = [&](const std::string&, std::int64_t& v) { put(&v, sizeof v); },
           .rng = [&](const std::string&, RngState& s) { put(s.s.data(), sizeof s.s); },
           .stats = [&](const std::string&, double* d, std::int64_t n) { put(d, sizeof(double) * n); }});
  return out;
}

// copy every piece of state from a to b (same configuration, any seed)
void copy_state(Agent& a, Agent& b) {
  std::vector<std::vector<float>> tensors;
  std::vector<std::int64_t> counters;
  std::vector<RngState> rngs;
  std::vector<std::vector<double>> stats;
  a.visit({.tensor = [&](const std::string&, float* d, std::int64_t r, std::int64_t c) { tensors.emplace_back(d, d + r * c); },
           .counter = [&](const std::string&, std::int64_t& v) { counters.push_back(v); },
           .rng = [&](const std::string&, RngState& s) { rngs.push_back(s); },
           .stats = [&](const std::string&, double* d, std::int64_t n) { stats.emplace_back(d, d + n); }});
  size_t t = 0, c = 0, r = 0, s = 0;
  b.visit({.tensor = [&](const std::string&, float* d, std::int64_t, std::int64_t) { std::copy(tensors[t].begin(), tensors[t].end(), d), ++t; },
           .counter = [&](const std::string&, std::int64_t& v) { v = counters[c++]; },
           .rng = [&](const std::string&, RngState& x) { x = rngs[r++]; },
           .stats = [&](const std::string&, double* d, std::int64_t) { std::copy(stats[s].begin(), stats[s].end(), d), ++s; }});
  CHECK(t == tensors.size());
  CHECK(s == stats.size());
}

std::vector<float> actions(Agent& a, const std::vector<float>& obs, int n, int act_dim, bool explore) {
  std::vector<float> out(static_cast<size_t>(n) * act_dim);
  Rng rng(11, StreamPurpose::kEnvSample, 0);
  a.act(obs, n, explore, rng, out);
  return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

TEST_CASE("registry: unique names, sectioned keys, defaults for code-built configs, clear errors") {
  std::set<std::string> names;
  for (const AlgorithmEntry* e : algorithms()) {
    CHECK(names.insert(e->name).second);
    CHECK(!e->description.empty());
    for (const ConfigKey& k : e->keys) CHECK(k.name.find('.') != std::string::npos);
    CHECK(e->update_flops(small_config(e->name), small_task()) > 0);
  }
  for (const char* n : {"sac", "td3", "sac-bonus", "oac"}) CHECK(names.count(n) == 1);
  // an AgentConfig built in code carries every algorithm's declared defaults
  const AgentConfig c;
  CHECK(c.settings.get_int("td3.policy_frequency") == 2);
  CHECK(c.settings.get_int("sac.policy_frequency") == 1);
  CHECK(c.settings.get_real("oac.delta") == 23.53);
  CHECK(c.settings.get_string("intrinsic.model") == "forward");
  AgentConfig bad;
  bad.algo = "sacc";
  try {
    (void)make_agent(bad, small_task(), 0);
    FAIL("an unknown algorithm was accepted");
  } catch (const Error& e) {
    const std::string m = e.what();
    CHECK(m.find("'sacc' is unknown") != std::string::npos);
    CHECK(m.find("sac-bonus") != std::string::npos);
  }
  AgentConfig wrong;
  CHECK_THROWS_AS(wrong.settings.set("oac.delta", std::int64_t{-1}), Error);
  CHECK_THROWS_AS(wrong.settings.set("intrinsic.model", std::string("icm")), Error);
  CHECK_THROWS_AS(wrong.settings.set("sac.nope", 1.0), Error);
}

TEST_CASE("every agent's visited state is complete: copied into another agent, it acts and learns bit for bit alike") {
  const TaskInfo task = small_task();
  for (const AlgorithmEntry* e : algorithms()) {
    for (const char* model : {"forward", "rnd"}) {
      const std::string model_name = model;
      CAPTURE(e->name);
      CAPTURE(model_name);
      AgentConfig c = small_config(e->name);
      c.settings.set("intrinsic.model", std::string(model));
      auto a = e->make(c, task, 1), b = e->make(c, task, 2);
      const MiniBatch batch = random_batch(task, c.batch_size, 3);
      Rng ra(4, StreamPurpose::kLearner, 0);
      for (int u = 0; u < 3; ++u) {
        a->observe(batch.obs, c.batch_size);
        a->update(batch, ra);
      }
      CHECK(state_bytes(*a) != state_bytes(*b));
      copy_state(*a, *b);
      CHECK(state_bytes(*a) == state_bytes(*b));
      for (bool explore : {false, true})
        CHECK(same_bits(actions(*a, batch.obs, 7, task.act_dim, explore), actions(*b, batch.obs, 7, task.act_dim, explore)));
      // the next observation and update too
      Rng rb = ra;
      a->observe(batch.next_obs, c.batch_size);
      b->observe(batch.next_obs, c.batch_size);
      a->update(batch, ra);
      b->update(batch, rb);
      CHECK(state_bytes(*a) == state_bytes(*b));
      if (std::string(e->name) != "sac-bonus") break;  // the intrinsic model matters to sac-bonus only
    }
  }
}

TEST_CASE("the baselines reduce to SAC: oac trains exactly SAC; sac-bonus with coef 0 trains SAC's networks") {
  const TaskInfo task = small_task();
  const MiniBatch batch = random_batch(task, 24, 5);
  auto sac = make_agent(small_config("sac"), task, 7);
  auto oac = make_agent(small_config("oac"), task, 7);
  AgentConfig zero = small_config("sac-bonus");
  zero.settings.set("bonus.coef", 0.0);
  auto bonus = make_agent(zero, task, 7);
  Rng r1(8, StreamPurpose::kLearner, 0), r2 = r1, r3 = r1;
  for (int u = 0; u < 4; ++u) {
    sac->update(batch, r1);
    oac->update(batch, r2);
    bonus->observe(batch.obs, 24);
    bonus->update(batch, r3);
  }
  // the deterministic policies are identical, the exploring ones differ (OAC's shift)
  CHECK(same_bits(actions(*sac, batch.obs, 5, task.act_dim, false), actions(*oac, batch.obs, 5, task.act_dim, false)));
  CHECK(same_bits(actions(*sac, batch.obs, 5, task.act_dim, false), actions(*bonus, batch.obs, 5, task.act_dim, false)));
  CHECK(same_bits(actions(*sac, batch.obs, 5, task.act_dim, true), actions(*bonus, batch.obs, 5, task.act_dim, true)));
  CHECK(!same_bits(actions(*sac, batch.obs, 5, task.act_dim, true), actions(*oac, batch.obs, 5, task.act_dim, true)));
  // and explore actions stay within the action bounds
  for (float x : actions(*oac, batch.obs, 5, task.act_dim, true)) CHECK((x >= -2.f && x <= 1.f));
  // with a positive coefficient the bonus changes the critics' targets
  auto bonus1 = make_agent(small_config("sac-bonus"), task, 7);
  Rng r4(8, StreamPurpose::kLearner, 0);
  for (int u = 0; u < 4; ++u) {
    bonus1->observe(batch.obs, 24);
    bonus1->update(batch, r4);
  }
  CHECK(!same_bits(actions(*sac, batch.obs, 5, task.act_dim, false), actions(*bonus1, batch.obs, 5, task.act_dim, false)));
  bool logged = false;
  for (const Metric& m : bonus1->metrics())
    if (std::string(m.name) == "explore/intrinsic_reward") logged = std::isfinite(m.value) && m.value > 0;
  CHECK(logged);
}

TEST_CASE("intrinsic model: a trained transition's reward falls; a novel state's stays higher (forward and RND)") {
  const TaskInfo task = small_task(4, 1);
  for (const char* model : {"forward", "rnd"}) {
    const std::string model_name = model;
    CAPTURE(model_name);
    Settings s(intrinsic_keys());
    s.set("intrinsic.model", std::string(model));
    s.set("intrinsic.hidden", std::vector<std::int64_t>{32, 32});
    s.set("intrinsic.reward_norm", false);
    s.set("intrinsic.reward_clip", 0.0);
    const int batch = 32;
    IntrinsicModel m(s, task, batch, 2, 3, 1.0);
    // visited: transitions near one state; statistics from a broad sample so that both fit
    MiniBatch visited = random_batch(task, batch, 1), novel = random_batch(task, batch, 2);
    Rng rng(5, StreamPurpose::kLearner, 1);
    for (int j = 0; j < batch; ++j)
      for (int i = 0; i < task.obs_dim; ++i) {
        visited.obs[j * 4 + i] = static_cast<float>(0.1 * rng.normal());
        visited.next_obs[j * 4 + i] = visited.obs[j * 4 + i] + 0.05f;
        novel.obs[j * 4 + i] = static_cast<float>(3.0 + 0.1 * rng.normal());
        novel.next_obs[j * 4 + i] = novel.obs[j * 4 + i] + 0.05f;
      }
    MiniBatch broad = random_batch(task, 512, 6);
    for (float& x : broad.obs) x *= 2.f;
    m.observe(broad.obs, 512);
    std::vector<float> z(batch), zn(batch);
    m.rewards(visited, z.data());
    const double first = m.raw_mean();
    for (int step = 0; step < 300; ++step) {
      m.rewards(visited, z.data());
      m.train();
    }
    m.rewards(visited, z.data());
    const double trained = m.raw_mean();
    m.rewards(novel, zn.data());
    const double fresh = m.raw_mean();
    MESSAGE(std::string(model) << ": visited " << first << " -> " << trained << ", novel " << fresh);
    CHECK(trained < 0.1 * first);
    CHECK(fresh > 10 * trained);
  }
}

TEST_CASE("intrinsic model's reward scale: decay 1 keeps the first batches' std (z~ fades as the model learns), 0.99 follows the recent ones") {
  const TaskInfo task = small_task(4, 1);
  const int batch = 32;
  double scaled[2], std_end[2], raw_end = 0;
  for (int k = 0; k < 2; ++k) {
    const double decay = k == 0 ? 1.0 : 0.99;
    Settings s(intrinsic_keys());
    s.set("intrinsic.hidden", std::vector<std::int64_t>{32, 32});
    IntrinsicModel m(s, task, batch, 1, 3, decay);
    // a learnable transition: s' = s + 0.05
    MiniBatch b = random_batch(task, batch, 1);
    for (size_t i = 0; i < b.obs.size(); ++i) b.next_obs[i] = b.obs[i] + 0.05f;
    m.observe(b.obs, batch);
    std::vector<float> z(batch);
    for (int step = 0; step < 1000; ++step) {
      m.rewards(b, z.data());
      m.train();
    }
    m.rewards(b, z.data());
    scaled[k] = m.scaled_mean();
    std_end[k] = m.reward_std();
    if (k == 0) raw_end = m.raw_mean();
    CHECK(m.raw_mean() == raw_end);  // the decay changes the scale only, not the model
    MESSAGE("decay " << decay << ": after 1000 steps raw z " << m.raw_mean() << ", std " << std_end[k] << ", z~ " << scaled[k]);
  }
  CHECK(std_end[1] < 0.2 * std_end[0]);
  CHECK(scaled[1] > 5 * scaled[0]);
}

TEST_CASE("cae-sac and cae-td3: the mixture draws the explorer with probability eta (binomial bound)") {
  const TaskInfo task = small_task();
  for (const std::string algo : {"cae-sac", "cae-td3"})
  for (double eta : {0.1, 0.25, 0.5, 0.9}) {
    CAPTURE(algo);
    CAPTURE(eta);
    AgentConfig c = small_config(algo);
    c.settings.set("cae.eta", eta);
    auto agent = make_agent(c, task, 3);
    const int n = 4000;
    const MiniBatch big = random_batch(task, n, 8);
    std::vector<float> out(static_cast<size_t>(n) * task.act_dim);
    Rng rng(12, StreamPurpose::kEnvSample, 0);
    std::vector<std::int64_t> episode(n, 0);
    std::vector<std::uint8_t> source(n);
    agent->act(big.obs, n, true, rng, out);  // not counted: act() is the probe's and the benches'
    agent->act_training(big.obs, n, rng, out, ActStep{episode, source});
    double all = 0;
    for (auto x : source) all += x;
    CHECK(std::abs(all / n - eta) < 4 * std::sqrt(eta * (1 - eta) / n));
    // the next update logs the explorer's share over the last block of 1000 training actions
    Rng learner(1, StreamPurpose::kLearner, 0);
    agent->update(random_batch(task, c.batch_size, 4), learner);
    const double frac = metric_value(*agent, "explore/explorer_fraction");
    CHECK(std::abs(frac - eta) < 4 * std::sqrt(eta * (1 - eta) / 1000));
    for (float x : out) CHECK((x >= -2.f && x <= 1.f));
  }
}

TEST_CASE("the leash's weight: 1/beta for cae-sac, sigma_e^2/beta for cae-td3 (sigma_e = td3.exploration_noise x scale)") {
  const TaskInfo task = small_task();  // actions in [-2, 1]: scale 1.5 in every dimension
  for (double beta : {1.0, 10.0})
    for (double noise : {0.1, 0.3}) {
      CAPTURE(beta);
      CAPTURE(noise);
      for (const std::string algo : {"cae-sac", "cae-td3"}) {
        CAPTURE(algo);
        AgentConfig c = small_config(algo);
        c.settings.set("cae.beta", beta);
        c.settings.set("td3.exploration_noise", noise);
        auto agent = make_agent(c, task, 3);
        Rng learner(1, StreamPurpose::kLearner, 0);
        agent->update(random_batch(task, c.batch_size, 4), learner);
        const double sigma = static_cast<double>(static_cast<float>(noise * 1.5));
        const double want = algo == "cae-sac" ? 1 / beta : sigma * sigma / beta;
        CHECK(metric_value(*agent, "explore/leash_weight") == doctest::Approx(want).epsilon(1e-6));
      }
    }
}

TEST_CASE("cae-sac and cae-td3 with eta = 0: the target policy and its training are SAC's / TD3's, bit for bit") {
  const TaskInfo task = small_task();
  for (const auto& [algo, base, n_base] : {std::tuple{"cae-sac", "sac", 8}, std::tuple{"cae-td3", "td3", 6}}) {
    CAPTURE(algo);
    AgentConfig c = small_config(algo);
    c.settings.set("cae.eta", 0.0);
    auto cae = make_agent(c, task, 7);
    auto plain = make_agent(small_config(base), task, 7);
    const MiniBatch batch = random_batch(task, 24, 9);
    Rng r1(8, StreamPurpose::kLearner, 0), r2 = r1;
    for (int u = 0; u < 5; ++u) {
      cae->observe(batch.obs, 24);
      cae->update(batch, r1);
      plain->update(batch, r2);
    }
    for (bool explore : {false, true})
      CHECK(same_bits(actions(*plain, batch.obs, 5, task.act_dim, explore), actions(*cae, batch.obs, 5, task.act_dim, explore)));
    // the same train/ metrics, and the learner stream moved alike
    for (int i = 0; i < n_base; ++i) CHECK(plain->metrics()[i].value == cae->metrics()[i].value);
    CHECK(r1.state() == r2.state());
    // the explorer learnt: it acts differently from the target now
    AgentConfig all = c;
    all.settings.set("cae.eta", 1.0);
    auto explorer_only = make_agent(all, task, 7);
    copy_state(*cae, *explorer_only);
    CHECK(!same_bits(actions(*plain, batch.obs, 5, task.act_dim, true), actions(*explorer_only, batch.obs, 5, task.act_dim, true)));
    bool kl_logged = false;
    for (const Metric& m : cae->metrics())
      if (std::string(m.name) == "explore/kl") kl_logged = std::isfinite(m.value);
    CHECK(kl_logged);
    // closed form (cae-sac) is >= 0; cae-td3's one-sample estimate need not be
    if (std::string(algo) == "cae-sac") CHECK(metric_value(*cae, "explore/kl") >= 0);
  }
}

namespace {

// the explorer's parameters (tensors named explorer/actor/...), as doubles
std::vector<double> explorer_actor(Agent& a) {
  std::vector<double> out;
  a.visit({.tensor = [&](const std::string& n, float* d, std::int64_t r, std::int64_t c) {
    if (n.rfind("explorer/actor/", 0) == 0) out.insert(out.end(), d, d + r * c);
  }});
  return out;
}

}  // namespace

TEST_CASE("cae-sac per-episode mixing: one component per episode and env, drawn with probability eta") {
  const TaskInfo task = small_task();
  const int n_env = 40, episodes = 80;
  for (double eta : {0.25, 0.5}) {
    CAPTURE(eta);
    AgentConfig c = small_config("cae-sac");
    c.settings.set("cae.eta", eta);
    c.settings.set("cae.mixing", std::string("episode"));
    auto agent = make_agent(c, task, 5);
    const MiniBatch obs = random_batch(task, n_env, 3);
    std::vector<float> out(static_cast<size_t>(n_env) * task.act_dim);
    std::vector<std::int64_t> episode(n_env);
    std::vector<std::uint8_t> source(n_env), again(n_env);
    Rng rng(2, StreamPurpose::kEnvSample, 0);
    std::int64_t explorer = 0;
    for (int k = 0; k < episodes; ++k) {
      // env i is in episode k + i: episodes of different envs do not line up
      for (int i = 0; i < n_env; ++i) episode[i] = k + i;
      agent->act_training(obs.obs, n_env, rng, out, ActStep{episode, source});
      // a later step of the same episodes acts with the same components
      agent->act_training(obs.obs, n_env, rng, out, ActStep{episode, again});
      CHECK(source == again);
      for (int i = 0; i < n_env; ++i) {
        REQUIRE((source[i] == 0 || source[i] == 1));
        explorer += source[i];
      }
    }
    // n_env x episodes distinct (env, episode) pairs, each an independent Bernoulli(eta)
    const double n = static_cast<double>(n_env) * episodes;
    const double frac = static_cast<double>(explorer) / n;
    CHECK(std::abs(frac - eta) < 4 * std::sqrt(eta * (1 - eta) / n));
  }
}

TEST_CASE("cae-sac step mixing: the logged explorer fraction is the recorded sources' over the last block of 1000") {
  const TaskInfo task = small_task();
  AgentConfig c = small_config("cae-sac");
  c.settings.set("cae.eta", 0.3);
  auto agent = make_agent(c, task, 5);
  const int n = 3000;
  const MiniBatch obs = random_batch(task, n, 3);
  std::vector<float> out(static_cast<size_t>(n) * task.act_dim);
  std::vector<std::int64_t> episode(n, 0);
  std::vector<std::uint8_t> source(n, 9);
  Rng rng(2, StreamPurpose::kEnvSample, 0);
  agent->act_training(obs.obs, n, rng, out, ActStep{episode, source});
  std::int64_t explorer = 0;
  for (auto s : source) {
    REQUIRE((s == 0 || s == 1));
    explorer += s;
  }
  Rng learner(1, StreamPurpose::kLearner, 0);
  agent->update(random_batch(task, c.batch_size, 4), learner);
  // blocks [0, 1000), [1000, 2000), [2000, 3000): the last one is logged
  std::int64_t last_block = 0;
  for (int j = 2000; j < 3000; ++j) last_block += source[j];
  CHECK(metric_value(*agent, "explore/explorer_fraction") == static_cast<double>(last_block) / 1000);
  // a fresh agent logs NaN until its first block is complete
  auto fresh = make_agent(c, task, 5);
  fresh->act_training(obs.obs, 999, rng, out, ActStep{episode, source});
  fresh->update(random_batch(task, c.batch_size, 4), learner);
  CHECK(std::isnan(metric_value(*fresh, "explore/explorer_fraction")));
  CHECK(std::abs(static_cast<double>(explorer) / n - 0.3) < 4 * std::sqrt(0.3 * 0.7 / n));
}

TEST_CASE("cae-sac: eta anneals linearly over cae.eta_anneal updates") {
  const TaskInfo task = small_task();
  AgentConfig c = small_config("cae-sac");
  c.settings.set("cae.eta", 1.0);
  c.settings.set("cae.eta_end", 0.0);
  c.settings.set("cae.eta_anneal", std::int64_t{4});
  auto agent = make_agent(c, task, 5);
  const int n = 2000;
  const MiniBatch obs = random_batch(task, n, 3);
  std::vector<float> out(static_cast<size_t>(n) * task.act_dim);
  std::vector<std::int64_t> episode(n, 0);
  std::vector<std::uint8_t> source(n);
  Rng rng(2, StreamPurpose::kEnvSample, 0), learner(1, StreamPurpose::kLearner, 0);
  const MiniBatch batch = random_batch(task, c.batch_size, 4);
  for (int u = 0; u <= 5; ++u) {
    CAPTURE(u);
    agent->act_training(obs.obs, n, rng, out, ActStep{episode, source});
    double frac = 0;
    for (auto s : source) frac += s;
    frac /= n;
    const double eta = std::max(0.0, 1.0 - u / 4.0);
    CHECK(std::abs(frac - eta) <= 4 * std::sqrt(eta * (1 - eta) / n) + 1e-12);
    agent->observe(batch.obs, c.batch_size);
    agent->update(batch, learner);
  }
}

TEST_CASE("cae-sac: with a large beta the explorer's update tends to SAC's on z~ (the leash's effect falls as 1/beta)") {
  const TaskInfo task = small_task();
  const MiniBatch batch = random_batch(task, 24, 9);
  // the explorer after a few updates, for a leash of weight 1/beta
  const auto explorer_after = [&](double beta, const std::string& kl) {
    AgentConfig c = small_config("cae-sac");
    c.settings.set("cae.beta", beta);
    c.settings.set("cae.kl", kl);
    auto a = make_agent(c, task, 7);
    Rng r(8, StreamPurpose::kLearner, 0);
    for (int u = 0; u < 4; ++u) {
      a->observe(batch.obs, 24);
      a->update(batch, r);
    }
    return explorer_actor(*a);
  };
  for (const std::string kl : {"closed", "sample"}) {
    CAPTURE(kl);
    const std::vector<double> limit = explorer_after(1e6, kl);
    std::vector<double> dist;
    for (double beta : {10.0, 100.0, 1000.0, 10000.0}) {
      const std::vector<double> x = explorer_after(beta, kl);
      REQUIRE(x.size() == limit.size());
      double d = 0;
      for (size_t i = 0; i < x.size(); ++i) d = std::max(d, std::abs(x[i] - limit[i]));
      MESSAGE(kl << " beta " << beta << ": max |phi - phi(beta = 1e6)| = " << d);
      dist.push_back(d);
    }
    // it falls with every tenfold beta, and by about 1/beta beyond 100 (measured: 100x from 100 to
    // 10000 in closed form, 370x for the noisier sample form)
    for (size_t i = 1; i < dist.size(); ++i) CHECK(dist[i] < dist[i - 1]);
    CHECK(dist[3] < 0.03 * dist[1]);
    CHECK(dist[3] > 0);
  }
}

TEST_CASE("cae-sac with cae.intrinsic = none: z = 0, the model is not trained, and the explorer still learns") {
  const TaskInfo task = small_task();
  AgentConfig c = small_config("cae-sac");
  c.settings.set("cae.intrinsic", std::string("none"));
  auto a = make_agent(c, task, 7);
  std::vector<double> model_before;
  a->visit({.tensor = [&](const std::string& n, float* d, std::int64_t r, std::int64_t cc) {
    if (n.rfind("intrinsic/model/", 0) == 0) model_before.insert(model_before.end(), d, d + r * cc);
  }});
  const std::vector<double> phi0 = explorer_actor(*a);
  const MiniBatch batch = random_batch(task, 24, 9);
  Rng r(8, StreamPurpose::kLearner, 0);
  for (int u = 0; u < 3; ++u) {
    a->observe(batch.obs, 24);
    a->update(batch, r);
  }
  std::vector<double> model_after;
  a->visit({.tensor = [&](const std::string& n, float* d, std::int64_t rr, std::int64_t cc) {
    if (n.rfind("intrinsic/model/", 0) == 0) model_after.insert(model_after.end(), d, d + rr * cc);
  }});
  CHECK(model_before == model_after);
  CHECK(metric_value(*a, "explore/intrinsic_reward") == 0);
  CHECK(explorer_actor(*a) != phi0);
}
