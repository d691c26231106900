// A fixture for build_include_rule_test (never compiled): a file of a module "engine" that
// includes what engine may not, twice.
#include "engine/nn/gemm.hpp"
#include "engine/rng.hpp"
#include "io/files/hdf5.hpp"
