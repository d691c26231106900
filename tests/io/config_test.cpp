// io/config: schema defaults, the override order, every rejection's message, the TOML round trip.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/io_support.hpp"
#include "engine/error.hpp"
#include "io/config/config.hpp"

using namespace curio;
using curio::test::contains;
using curio::test::error_of;

namespace {

// a small example schema (the real one belongs to the training loop)
std::vector<ConfigKey> example_schema() {
  return {
      config_int("train.batch_size", 256, 1, 65536, "mini-batch size per gradient update"),
      config_real("train.gamma", 0.99, 0, 1, "discount factor"),
      config_real("train.lr", 3e-4, 0, 1, "Adam learning rate"),
      config_bool("train.deterministic", false, "bit-identical results for a fixed thread count"),
      config_enum("algo.name", "sac", {"sac", "td3"}, "which algorithm trains"),
      config_real("algo.sac.tau", 0.005, 0, 1, "Polyak averaging coefficient"),
      config_string("env.id", "Pendulum-v1", "task id"),
      config_int_list("net.hidden", {256, 256}, 1, 4096, "hidden layer sizes"),
  };
}

// a TOML file in a fresh temporary directory, named run.toml
struct TempToml {
  std::filesystem::path dir;
  std::string path;
  explicit TempToml(const std::string& text) {
    static int counter = 0;
    dir = std::filesystem::temp_directory_path() /
          ("curio_config_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::create_directories(dir);
    path = (dir / "run.toml").string();
    std::ofstream(path) << text;
  }
  ~TempToml() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

TEST_CASE("config: defaults come from the schema") {
  const Config config(example_schema());
  CHECK(config.get_int("train.batch_size") == 256);
  CHECK(config.get_real("train.gamma") == 0.99);
  CHECK_FALSE(config.get_bool("train.deterministic"));
  CHECK(config.get_string("algo.name") == "sac");
  CHECK(config.get_string("env.id") == "Pendulum-v1");
  CHECK(config.get_int_list("net.hidden") == std::vector<std::int64_t>{256, 256});
  CHECK(config.origin("train.gamma") == ConfigOrigin::kDefault);
}

TEST_CASE("config: defaults <- file <- flags <- --set") {
  const TempToml file("[train]\nbatch_size = 128\ngamma = 0.9\n[algo]\nname = \"td3\"\n[algo.sac]\ntau = 0.01\n");
  ConfigSources sources;
  sources.file = file.path;
  sources.flags = {{"train.batch_size", std::int64_t{64}}, {"env.id", std::string("Hopper-v4")}};
  sources.sets = {"train.batch_size=32"};
  const Config config = resolve_config(example_schema(), sources);
  CHECK(config.get_int("train.batch_size") == 32);  // --set wins over the flag and the file
  CHECK(config.origin("train.batch_size") == ConfigOrigin::kSet);
  CHECK(config.get_string("env.id") == "Hopper-v4");  // flag over default
  CHECK(config.origin("env.id") == ConfigOrigin::kFlag);
  CHECK(config.get_real("train.gamma") == 0.9);  // file over default
  CHECK(config.origin("train.gamma") == ConfigOrigin::kFile);
  CHECK(config.get_string("algo.name") == "td3");
  CHECK(config.get_real("algo.sac.tau") == 0.01);  // nested section
  CHECK(config.get_real("train.lr") == 3e-4);      // untouched default
}

TEST_CASE("config: unknown key and unknown section suggest the closest") {
  Config config(example_schema());
  const std::string key = error_of([&] { config.load_toml("[train]\nbatch_sise = 3\n", "run.toml"); });
  CHECK(contains(key, "unknown key train.batch_sise in run.toml"));
  CHECK(contains(key, "did you mean train.batch_size?"));
  const std::string dotted = error_of([&] { config.load_toml("train.gama = 0.5\n", "run.toml"); });
  CHECK(contains(dotted, "unknown key train.gama in run.toml; did you mean train.gamma?"));
  const std::string root = error_of([&] { config.load_toml("seed = 3\n", "run.toml"); });
  CHECK(contains(root, "unknown key seed in run.toml"));
  const std::string section = error_of([&] { config.load_toml("[trian]\nbatch_size = 3\n", "run.toml"); });
  CHECK(contains(section, "unknown section [trian] in run.toml"));
  CHECK(contains(section, "did you mean [train]?"));
  CHECK(contains(section, "known sections: train, algo, algo.sac, env, net"));
  const std::string as_value = error_of([&] { config.load_toml("train = 5\n", "run.toml"); });
  CHECK(contains(as_value, "key train in run.toml: [train] is a section"));
}

TEST_CASE("config: skip_unknown passes over undeclared keys and sections, still checks declared ones") {
  Config config(example_schema());
  config.load_toml("[train]\nbatch_sise = 3\ngamma = 0.5\n[gone]\nx = 1\n[algo.sac]\ntau = 0.02\n", "old.toml",
                   /*skip_unknown=*/true);
  CHECK(config.get_real("train.gamma") == 0.5);
  CHECK(config.get_real("algo.sac.tau") == 0.02);
  CHECK(config.get_int("train.batch_size") == 256);  // the misspelt key changed nothing
  CHECK(contains(error_of([&] { config.load_toml("[train]\ngamma = \"x\"\nold = 1\n", "old.toml", true); }),
                 "train.gamma"));
  CHECK(config_value_toml(config.value("train.gamma")) == "0.5");
  CHECK(config_value_toml(config.value("net.hidden")) == "[256, 256]");
}

TEST_CASE("config: wrong types name the key, the file, expected and actual") {
  Config config(example_schema());
  CHECK(contains(error_of([&] { config.load_toml("[train]\nbatch_size = \"big\"\n", "run.toml"); }),
                 "key train.batch_size in run.toml: expected an integer, got string \"big\""));
  CHECK(contains(error_of([&] { config.load_toml("[train]\nbatch_size = 2.5\n", "run.toml"); }),
                 "key train.batch_size in run.toml: expected an integer, got float 2.5"));
  CHECK(contains(error_of([&] { config.load_toml("[train]\ndeterministic = 1\n", "run.toml"); }),
                 "key train.deterministic in run.toml: expected a boolean (true or false), got integer 1"));
  CHECK(contains(error_of([&] { config.load_toml("[env]\nid = 3\n", "run.toml"); }),
                 "key env.id in run.toml: expected a string, got integer 3"));
  CHECK(contains(error_of([&] { config.load_toml("[net]\nhidden = [64, \"x\"]\n", "run.toml"); }),
                 "key net.hidden in run.toml: expected a list of integers, got string \"x\" at index 1"));
  CHECK(contains(error_of([&] { config.load_toml("[net]\nhidden = 64\n", "run.toml"); }),
                 "key net.hidden in run.toml: expected a list of integers, got integer 64"));
  CHECK(contains(error_of([&] { config.load_toml("[train.batch_size]\nx = 1\n", "run.toml"); }),
                 "key train.batch_size in run.toml: expected an integer, got a table"));
  // an integer literal is fine for a real key
  config.load_toml("[train]\ngamma = 1\n", "run.toml");
  CHECK(config.get_real("train.gamma") == 1.0);
}

TEST_CASE("config: out-of-range values and values outside the choices") {
  Config config(example_schema());
  const std::string gamma = error_of([&] { config.load_toml("[train]\ngamma = 1.5\n", "run.toml"); });
  CHECK(contains(gamma, "run.toml"));
  CHECK(contains(gamma, "train.gamma = 1.5 is out of range [0, 1]"));
  CHECK(contains(error_of([&] { config.load_toml("[train]\nbatch_size = 0\n", "run.toml"); }),
                 "train.batch_size = 0 is out of range [1, 65536]"));
  CHECK(contains(error_of([&] { config.load_toml("[train]\ngamma = nan\n", "run.toml"); }), "train.gamma = nan is not a number"));
  CHECK(contains(error_of([&] { config.load_toml("[net]\nhidden = [64, 0]\n", "run.toml"); }),
                 "net.hidden = [64, 0]: element 1 (0) is out of range [1, 4096]"));
  const std::string algo = error_of([&] { config.load_toml("[algo]\nname = \"ppo\"\n", "run.toml"); });
  CHECK(contains(algo, "key algo.name in run.toml: algo.name = \"ppo\" is not one of: sac, td3"));
  // flags and --set are checked the same way
  CHECK(contains(error_of([&] { config.set_real("train.gamma", -0.5); }),
                 "key train.gamma from the command line: train.gamma = -0.5 is out of range [0, 1]"));
  CHECK(contains(error_of([&] { config.apply_set("algo.name=ppo"); }), "is not one of: sac, td3"));
}

TEST_CASE("config: malformed TOML reports line and column; a bad file changes nothing") {
  Config config(example_schema());
  const std::string message = error_of([&] { config.load_toml("[train]\nbatch_size = 64\ngamma = = 3\n", "run.toml"); });
  CHECK(contains(message, "malformed TOML in run.toml at line 3, column"));
  const std::string unclosed = error_of([&] { config.load_toml("[train\n", "run.toml"); });
  CHECK(contains(unclosed, "malformed TOML in run.toml at line 1"));
  // all or nothing: the valid first key of a failing file is not applied
  CHECK(!error_of([&] { config.load_toml("[train]\nbatch_size = 64\ngamma = 7\n", "run.toml"); }).empty());
  CHECK(config.get_int("train.batch_size") == 256);
  // a missing file
  CHECK(contains(error_of([&] { config.load_file("/nonexistent/run.toml"); }), "config file /nonexistent/run.toml cannot be read"));
  // the file name is the one given
  const TempToml file("[train]\nbatch_size = \"big\"\n");
  CHECK(contains(error_of([&] { config.load_file(file.path); }), "key train.batch_size in " + file.path + ": expected an integer"));
}

TEST_CASE("config: --set parses TOML values, bare strings and bracket-less lists") {
  Config config(example_schema());
  config.apply_set("train.batch_size=512");
  config.apply_set(" train.gamma = 0.95 ");
  config.apply_set("train.deterministic=true");
  config.apply_set("env.id=Hopper-v4");
  config.apply_set("algo.name=\"td3\"");
  config.apply_set("net.hidden=64,32");
  config.apply_set("algo.sac.tau=1e-3");
  config.apply_set("train.lr=.5");
  CHECK(config.get_int("train.batch_size") == 512);
  CHECK(config.get_real("train.gamma") == 0.95);
  CHECK(config.get_bool("train.deterministic"));
  CHECK(config.get_string("env.id") == "Hopper-v4");
  CHECK(config.get_string("algo.name") == "td3");
  CHECK(config.get_int_list("net.hidden") == std::vector<std::int64_t>{64, 32});
  CHECK(config.get_real("algo.sac.tau") == 1e-3);
  CHECK(config.get_real("train.lr") == 0.5);
  config.apply_set("net.hidden=[128]");
  CHECK(config.get_int_list("net.hidden") == std::vector<std::int64_t>{128});
}

TEST_CASE("config: malformed --set and bad --set values") {
  Config config(example_schema());
  CHECK(contains(error_of([&] { config.apply_set("train.batch_size"); }),
                 "malformed --set 'train.batch_size': expected section.key=value"));
  CHECK(contains(error_of([&] { config.apply_set("=5"); }), "malformed --set '=5'"));
  CHECK(contains(error_of([&] { config.apply_set("train.batch_size="); }), "malformed --set"));
  CHECK(contains(error_of([&] { config.apply_set("batch_size=5"); }), "malformed --set"));
  CHECK(contains(error_of([&] { config.apply_set("train.batch_size=big"); }),
                 "key train.batch_size in --set 'train.batch_size=big': expected an integer, got \"big\""));
  CHECK(contains(error_of([&] { config.apply_set("train.batch_size=1 x=2"); }), "expected an integer"));
  CHECK(contains(error_of([&] { config.apply_set("train.batchsize=5"); }),
                 "unknown key train.batchsize in --set 'train.batchsize=5'; did you mean train.batch_size?"));
  CHECK(contains(error_of([&] { config.apply_set("train.gamma=2"); }), "train.gamma = 2 is out of range [0, 1]"));
}

TEST_CASE("config: typed flags, and getters that check the declared type") {
  Config config(example_schema());
  config.set_int("train.gamma", 1);  // an integer widens to a real key
  CHECK(config.get_real("train.gamma") == 1.0);
  CHECK(contains(error_of([&] { config.set_string("train.batch_size", "x"); }),
                 "key train.batch_size from the command line: expected an integer"));
  CHECK(contains(error_of([&] { config.set_int("nope.x", 1); }), "unknown key nope.x from the command line"));
  CHECK(contains(error_of([&] { (void)config.get_int("train.gamma"); }), "'train.gamma' is a real key"));
  CHECK(contains(error_of([&] { (void)config.get_int("train.nope"); }), "not declared"));
}

TEST_CASE("config: a bad schema is rejected") {
  CHECK(contains(error_of([] { Config({config_int("nosection", 1, 0, 2, "")}); }), "has no section"));
  CHECK(contains(error_of([] { Config({config_int("a.b", 1, 0, 2, ""), config_int("a.b", 1, 0, 2, "")}); }), "declared twice"));
  CHECK(contains(error_of([] { Config({config_int("a.b", 5, 0, 2, "")}); }), "out of range"));
  CHECK(contains(error_of([] { Config({config_enum("a.b", "x", {"y"}, "")}); }), "is not one of: y"));
  CHECK(contains(error_of([] { Config({config_int("a.b", 1, 0, 2, ""), config_int("a.b.c", 1, 0, 2, "")}); }),
                 "is also the section"));
}

TEST_CASE("config: to_toml writes docs as comments and parses back to the same values") {
  Config config(example_schema());
  config.set_int("train.batch_size", 100);
  config.set_real("train.gamma", 0.1);  // not exact in binary: the shortest text must read back
  config.set_real("train.lr", 1e-5);
  config.set_bool("train.deterministic", true);
  config.set_string("algo.name", "td3");
  config.set_real("algo.sac.tau", 1.0 / 3.0);
  config.set_string("env.id", "quote \" backslash \\ newline \n tab \t é");
  config.set_int_list("net.hidden", {400, 300, 7});
  const std::string text = config.to_toml();

  // grouped by section, each key with its doc comment right above its type line and value
  CHECK(contains(text, "[train]\n# mini-batch size per gradient update\n# integer in [1, 65536]; default 256\nbatch_size = 100\n"));
  CHECK(contains(text, "[algo.sac]\n# Polyak averaging coefficient\n"));
  CHECK(contains(text, "# one of sac, td3; default \"sac\"\nname = \"td3\"\n"));
  CHECK(text.find("[train]") < text.find("[algo]"));

  // the round trip gives back every value exactly
  Config back(example_schema());
  back.load_toml(text, "printed.toml");
  CHECK(back.get_int("train.batch_size") == 100);
  CHECK(back.get_real("train.gamma") == 0.1);
  CHECK(back.get_real("train.lr") == 1e-5);
  CHECK(back.get_bool("train.deterministic"));
  CHECK(back.get_string("algo.name") == "td3");
  CHECK(back.get_real("algo.sac.tau") == 1.0 / 3.0);
  CHECK(back.get_string("env.id") == config.get_string("env.id"));
  CHECK(back.get_int_list("net.hidden") == std::vector<std::int64_t>{400, 300, 7});
  CHECK(back.to_toml() == text);

  // defaults print and read back too (whole-number reals keep a '.0')
  Config defaults(example_schema());
  defaults.set_real("train.gamma", 1.0);
  CHECK(contains(defaults.to_toml(), "gamma = 1.0\n"));
  Config again(example_schema());
  again.load_toml(defaults.to_toml(), "defaults.toml");
  CHECK(again.to_toml() == defaults.to_toml());
}
