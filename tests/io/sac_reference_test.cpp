// One SAC update, and two TD3 updates, against independent references: scripts/sac_reference.py
// and scripts/td3_reference.py recompute them in numpy (float64) from the documented equations
// (CleanRL's losses, Adam, Polyak, TD3's smoothing and delay) on the same networks, mini-batch and
// noise, and compare every parameter and loss. The cases are written in double precision, so
// agreement is to rounding (1e-9 relative), and with 1 and 4 shards.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

#include "algorithms/sac/update.hpp"
#include "algorithms/td3/update.hpp"
#include "io/files/hdf5.hpp"
#include "support/io_support.hpp"

using namespace curio;
using namespace curio::nn;
namespace fs = std::filesystem;

namespace {

Matrix<double> random(int rows, int cols, std::uint64_t seed, double lo, double hi, bool normal = false) {
  Rng rng(seed, StreamPurpose::kLearner, 5);
  Matrix<double> m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = normal ? rng.normal() : rng.uniform(lo, hi);
  return m;
}

// a (dim x B) column-major matrix is the (B, dim) row-major array the file holds
std::vector<double> rows_of(const Matrix<double>& m) { return std::vector<double>(m.data(), m.data() + m.size()); }

template <class State>
void write_nets(h5::File& f, const std::string& group, State& st, std::initializer_list<const char*> nets) {
  f.create_group(group);
  for (const char* net : nets) f.create_group(group + "/" + net);
  st.visit(
      [&](const std::string& name, TensorRef<double> t) {
        if (name.find("_adam") != std::string::npos) return;
        std::vector<double> rm(static_cast<size_t>(t.rows * t.cols));
        copy_to_row_major(t, rm.data());
        if (name == "log_alpha") f.write<double>(group + "/log_alpha", rm, {1});
        else if (t.cols == 1) f.write<double>(group + "/" + name, rm, {static_cast<h5::Size>(t.rows)});
        else f.write<double>(group + "/" + name, rm, {static_cast<h5::Size>(t.rows), static_cast<h5::Size>(t.cols)});
      },
      [](const std::string&, std::int64_t&) {});
}

// the mini-batch of both cases (5 observations, 3 actions, two terminal samples) and the file that
// carries it to the reference, with the action bounds' scale and bias (and the bounds themselves)
// the shapes both reference cases use (SacParams or Td3Params): 5 observations, 3 actions with
// unequal bounds, 16 x 12 networks, a mini-batch of 32 in `shards` shards
template <class P>
P case_shapes(int shards) {
  P p;
  p.obs_dim = 5;
  p.act_dim = 3;
  p.hidden = {16, 12};
  p.batch_size = 32;
  p.n_shards = shards;
  p.action_low = {-2.0, -1.0, 0.0};
  p.action_high = {2.0, 1.0, 0.5};
  return p;
}

struct Case {
  Matrix<double> obs, actions, rewards, next_obs, dones;
  explicit Case(int B)
      : obs(random(5, B, 1, 0, 0, true)),
        actions(random(3, B, 3, -1, 1)),
        rewards(random(1, B, 4, -1, 1)),
        next_obs(random(5, B, 2, 0, 0, true)),
        dones(Matrix<double>::Zero(1, B)) {
    dones(0, 5) = dones(0, 17) = 1;
  }
};

// a (dim x B) matrix as the (B,) or (B, dim) dataset `name`
void put(h5::File& f, const char* name, const Matrix<double>& m) {
  const auto B = static_cast<h5::Size>(m.cols());
  if (m.rows() == 1) f.write<double>(name, rows_of(m), {B});
  else f.write<double>(name, rows_of(m), {B, static_cast<h5::Size>(m.rows())});
}

void put_case(h5::File& f, const Case& c, const std::vector<double>& low, const std::vector<double>& high) {
  std::vector<double> scale, bias;
  for (size_t i = 0; i < low.size(); ++i) {
    scale.push_back((high[i] - low[i]) / 2);
    bias.push_back((high[i] + low[i]) / 2);
  }
  const auto n = static_cast<h5::Size>(low.size());
  f.write<double>("scale", scale, {n});
  f.write<double>("bias", bias, {n});
  f.write<double>("low", low, {n});
  f.write<double>("high", high, {n});
  put(f, "obs", c.obs);
  put(f, "actions", c.actions);
  put(f, "rewards", c.rewards);
  put(f, "next_obs", c.next_obs);
  put(f, "dones", c.dones);
}

// run scripts/<script> on the case file and check that it agrees; removes the file
void check_reference(const char* script, const fs::path& path) {
  const auto r = curio::test::run_command("/usr/bin/python3 " + std::string(CURIO_SOURCE_DIR) + "/scripts/" + script + " " +
                                          path.string());
  INFO(r.out);
  MESSAGE(r.out);
  CHECK(r.code == 0);
  CHECK(curio::test::contains(r.out, "largest relative difference"));
  fs::remove(path);
}

}  // namespace

TEST_CASE("one SAC update equals an independent numpy reference of the same losses and steps") {
  for (int shards : {1, 4}) {
    CAPTURE(shards);
    SacParams p = case_shapes<SacParams>(shards);
    p.alpha = 0.3;  // log alpha starts at log 0.3
    const int B = p.batch_size;
    SacState<double> st = sac_init<double>(p, 9);
    SacWorkspace<double> ws(p);
    Case c(B);
    for (int j = 0; j < 3; ++j) c.actions(0, j) *= 2;
    const Matrix<double> noise_next = random(3, B, 5, 0, 0, true), noise_pi = random(3, B, 6, 0, 0, true);

    const fs::path path = fs::temp_directory_path() / ("curio_sac_reference_" + std::to_string(getpid()) + ".h5");
    h5::File f = h5::File::create(path.string());
    f.write_real_attr("gamma", p.gamma);
    f.write_real_attr("tau", p.tau);
    f.write_real_attr("q_lr", p.q_lr);
    f.write_real_attr("policy_lr", p.policy_lr);
    f.write_real_attr("target_entropy", -static_cast<double>(p.act_dim));
    f.write_real_attr("adam_beta1", p.adam_beta1);
    f.write_real_attr("adam_beta2", p.adam_beta2);
    f.write_real_attr("adam_eps", p.adam_eps);
    put_case(f, c, p.action_low, p.action_high);
    put(f, "noise_next", noise_next);
    put(f, "noise_pi", noise_pi);
    write_nets(f, "before", st, {"actor", "qf1", "qf2", "qf1_target", "qf2_target"});

    SacMetrics m;
    const SacBatch<double> batch{cview(c.obs),    cview(c.actions),   cview(c.rewards), cview(c.next_obs),
                                 cview(c.dones), cview(noise_next), cview(noise_pi)};
    sac_update(p, st, ws, batch, m);
    REQUIRE(m.actor_updated);
    write_nets(f, "after", st, {"actor", "qf1", "qf2", "qf1_target", "qf2_target"});
    {
      h5::Group metrics = f.create_group("metrics");
      metrics.write_real_attr("qf1_loss", m.qf1_loss);
      metrics.write_real_attr("qf2_loss", m.qf2_loss);
      metrics.write_real_attr("actor_loss", m.actor_loss);
      metrics.write_real_attr("alpha_loss", m.alpha_loss);
    }
    f.close();
    check_reference("sac_reference.py", path);  // the largest difference: 6.1e-16 (1 shard), 4.5e-16 (4)
  }
}

TEST_CASE("two TD3 updates (actor and targets, then critics only) equal an independent numpy reference") {
  for (int shards : {1, 4}) {
    CAPTURE(shards);
    Td3Params p = case_shapes<Td3Params>(shards);
    p.learning_rate = 1e-2;  // large steps, so that a wrong term shows
    const int B = p.batch_size;
    Td3State<double> st = td3_init<double>(p, 9);
    // distinct targets, so that a swapped network shows; the target actor scaled up until its tanh
    // saturates, so that a' meets the action bounds and their clip acts
    for (Mlp<double>* m : {&st.qf1_target, &st.qf2_target}) m->params() *= 0.9;
    st.actor_target.params() *= 4.0;
    // and the two target critics' output biases equal, so that neither is below the other on every
    // sample and the min in the TD target picks each of them somewhere
    double* b1 = nullptr;
    st.qf1_target.visit([&](const std::string& t, TensorRef<double> r) { if (t == "b2") b1 = r.data; });
    st.qf2_target.visit([&](const std::string& t, TensorRef<double> r) { if (t == "b2") *r.data = *b1; });
    Td3Workspace<double> ws(p);
    Case c(B);
    for (int j = 0; j < B; ++j) c.actions(0, j) *= 2;
    // large enough that the smoothing clip (0.5 / 0.2 = 2.5 sigma) and the action bounds both act
    Matrix<double> noise_next = random(3, B, 5, 0, 0, true) * 2.0;

    const fs::path path = fs::temp_directory_path() / ("curio_td3_reference_" + std::to_string(getpid()) + ".h5");
    h5::File f = h5::File::create(path.string());
    f.write_real_attr("gamma", p.gamma);
    f.write_real_attr("tau", p.tau);
    f.write_real_attr("learning_rate", p.learning_rate);
    f.write_real_attr("policy_noise", p.policy_noise);
    f.write_real_attr("noise_clip", p.noise_clip);
    f.write_real_attr("adam_beta1", p.adam_beta1);
    f.write_real_attr("adam_beta2", p.adam_beta2);
    f.write_real_attr("adam_eps", p.adam_eps);
    put_case(f, c, p.action_low, p.action_high);
    put(f, "noise_next", noise_next);
    const std::initializer_list<const char*> nets{"actor", "actor_target", "qf1", "qf2", "qf1_target", "qf2_target"};
    write_nets(f, "before", st, nets);
    const Td3Batch<double> batch{cview(c.obs), cview(c.actions), cview(c.rewards), cview(c.next_obs), cview(c.dones), cview(noise_next)};
    for (int u : {0, 1}) {
      Td3Metrics m;
      td3_update(p, st, ws, batch, m);
      CHECK(m.actor_updated == (u == 0));
      write_nets(f, "after" + std::to_string(u), st, nets);
      h5::Group metrics = f.create_group("metrics" + std::to_string(u));
      metrics.write_real_attr("qf1_loss", m.qf1_loss);
      metrics.write_real_attr("qf2_loss", m.qf2_loss);
      if (m.actor_updated) metrics.write_real_attr("actor_loss", m.actor_loss);
    }
    f.close();
    check_reference("td3_reference.py", path);
  }
}
