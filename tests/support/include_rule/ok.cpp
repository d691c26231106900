// A fixture for build_include_rule_test (never compiled): a file of a module "engine" that keeps
// to engine's rule.
#include <vector>

#include "engine/rng.hpp"
#include "local.hpp"
