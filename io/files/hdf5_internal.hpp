#pragma once
// Internal to io/files/hdf5*.cpp: the helpers every part of the HDF5 wrappers shares (error text
// from HDF5's error stack, the checked call, native types). Not part of the wrappers' interface.
#include <hdf5.h>

#include <string>
#include <string_view>
#include <vector>

#include "io/files/hdf5.hpp"

namespace curio::h5::detail {

// switch off HDF5's automatic error printing on this thread (once)
void quiet();
// the innermost description on HDF5's error stack of this thread, then clear it
std::string hdf5_detail();
// throw curio::Error "file F: <operation> <object> failed: <HDF5's innermost error>[; system]"
[[noreturn]] void fail(const std::string& file, std::string_view operation, const std::string& object,
                       const std::string& system = "");
// throw on a negative HDF5 return value
template <class T>
T ok(T result, const std::string& file, std::string_view operation, const std::string& object) {
  if (result < 0) fail(file, operation, object);
  return result;
}
std::vector<hsize_t> to_hsize(const Shape& shape);
// the enum {FALSE = 0, TRUE = 1} over int8 that h5py maps to numpy.bool_ (created once, never closed)
hid_t bool_type();
hid_t native_type(Dtype dtype);
std::string object_label(std::string_view kind, const std::string& path);
// a variable-length UTF-8 string type owned by the caller
hid_t make_vlen_utf8();

}  // namespace curio::h5::detail
