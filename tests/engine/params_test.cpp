#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

#include "engine/error.hpp"
#include "engine/params.hpp"

using namespace curio;

static ParamSet sample() {
  return ParamSet("Task-v0", {{"alpha", 1.0, 0.0, 2.0, "a"}, {"flag", 1, 0, 1, "b", ParamKind::kFlag}, {"steps", 5, 1, 100, "c", ParamKind::kInteger}});
}

TEST_CASE("parameters are set by name within range") {
  ParamSet p = sample();
  p.set_from_string("alpha=1.5");
  CHECK(p.get("alpha") == 1.5);
  p.set_from_string("flag=false");
  CHECK_FALSE(p.flag("flag"));
}

TEST_CASE("unknown names, bad values and out-of-range values are rejected with their names") {
  ParamSet p = sample();
  auto message = [&](const std::string& s) {
    try {
      p.set_from_string(s);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string unknown = message("alpah=1");
  CHECK(unknown.find("unknown parameter 'alpah'") != std::string::npos);
  CHECK(unknown.find("alpha") != std::string::npos);  // lists the known ones
  CHECK(message("alpha=3").find("out of range [0, 2]") != std::string::npos);
  CHECK(message("alpha=nan").find("alpha") != std::string::npos);
  CHECK(message("alpha=abc").find("not a number") != std::string::npos);
  CHECK(message("alpha").find("name=value") != std::string::npos);
  CHECK(message("flag=0.5").find("must be 0 or 1") != std::string::npos);
  CHECK(message("steps=2.5").find("whole number") != std::string::npos);
  CHECK(message("alpha=inf").find("out of range") != std::string::npos);
  CHECK(p.get("alpha") == 1.0);  // unchanged by the failures
  ParamSet unbounded("T", {{"hi", 1.0, 0.0, std::numeric_limits<double>::infinity(), ""}});
  unbounded.set_from_string("hi=inf");
  CHECK(std::isinf(unbounded.get("hi")));
}
