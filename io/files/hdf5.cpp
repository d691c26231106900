// RAII wrappers over the HDF5 C API, in four parts: this file (the error text, dtypes, handles,
// dataspaces, datatypes, property lists), hdf5_objects.cpp (attributes, groups, links, files),
// hdf5_dataset.cpp (typed array reads and writes, root stamps) and child_read.cpp (a read tried
// in a child process first).
// Each failing HDF5 call becomes a curio::Error "file F: <operation> <object> failed: <HDF5's
// innermost error text>"; the automatic error printer is switched off per thread (HDF5 keeps
// its error stacks per thread in a thread-safe build).
#include "io/files/hdf5.hpp"
#include "io/files/hdf5_internal.hpp"

#include <hdf5.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "engine/error.hpp"

namespace curio::h5 {

static_assert(std::is_same_v<Hid, hid_t>, "hid_t is a 64-bit integer in HDF5 >= 1.10");
static_assert(sizeof(Size) == sizeof(hsize_t));
static_assert(kUnlimited == static_cast<Size>(H5S_UNLIMITED));

namespace detail {

// switch off HDF5's automatic error printing on this thread (once)
void quiet() {
  thread_local bool done = false;
  if (!done) {
    // no library shutdown in an atexit handler (before any other HDF5 call, or it has no effect):
    // a file whose close failed (a full disk) stays open inside HDF5, and H5_term_library crashed
    // closing it at exit (SIGSEGV in H5F__close_cb). The kernel closes the descriptors anyway;
    // scratch files are closed properly (FileOptions::scratch).
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    done = true;
  }
}

// the innermost description on HDF5's error stack of this thread, then clear it
std::string hdf5_detail() {
  std::string detail;
  auto walk = [](unsigned, const H5E_error2_t* err, void* data) -> herr_t {
    if (err != nullptr && err->desc != nullptr && err->desc[0] != '\0') *static_cast<std::string*>(data) = err->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk, &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

void fail(const std::string& file, std::string_view operation, const std::string& object, const std::string& system) {
  std::string message = "file " + file + ": " + std::string(operation);
  if (!object.empty()) message += " " + object;
  message += " failed";
  std::string detail = hdf5_detail();
  if (!system.empty()) detail += (detail.empty() ? "" : "; ") + system;
  if (!detail.empty()) message += ": " + detail;
  // HDF5 ≥ 1.10 flock()s files: say what to do about it
  if (detail.find("unable to lock file") != std::string::npos)
    message += " (another process, e.g. h5py, holds the file open; close it, or disable locking with "
               "HDF5_USE_FILE_LOCKING=FALSE)";
  throw Error(message);
}

// throw on a negative HDF5 return value

std::vector<hsize_t> to_hsize(const Shape& shape) { return std::vector<hsize_t>(shape.begin(), shape.end()); }

// the enum {FALSE = 0, TRUE = 1} over int8 that h5py maps to numpy.bool_ (created once, never closed)
hid_t bool_type() {
  static const hid_t type = [] {
    const hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
    signed char v = 0;
    H5Tenum_insert(t, "FALSE", &v);
    v = 1;
    H5Tenum_insert(t, "TRUE", &v);
    return t;
  }();
  return type;
}

hid_t native_type(Dtype dtype) {
  switch (dtype) {
    case Dtype::kUint64: return H5T_NATIVE_UINT64;
    case Dtype::kBool: return bool_type();
    case Dtype::kFloat32: return H5T_NATIVE_FLOAT;
    case Dtype::kFloat64: return H5T_NATIVE_DOUBLE;
    case Dtype::kInt32: return H5T_NATIVE_INT32;
    case Dtype::kInt64: return H5T_NATIVE_INT64;
    case Dtype::kUint8: return H5T_NATIVE_UINT8;
  }
  return H5T_NATIVE_DOUBLE;
}

std::string object_label(std::string_view kind, const std::string& path) { return std::string(kind) + " " + path; }

// a variable-length UTF-8 string type owned by the caller
hid_t make_vlen_utf8() {
  const hid_t type = H5Tcopy(H5T_C_S1);
  if (type < 0) return type;
  if (H5Tset_size(type, H5T_VARIABLE) < 0 || H5Tset_cset(type, H5T_CSET_UTF8) < 0) {
    H5Tclose(type);
    return -1;
  }
  return type;
}

}  // namespace detail

using namespace detail;

std::size_t dtype_size(Dtype dtype) {
  switch (dtype) {
    case Dtype::kUint64: return 8;
    case Dtype::kBool: return 1;
    case Dtype::kFloat32: return 4;
    case Dtype::kFloat64: return 8;
    case Dtype::kInt32: return 4;
    case Dtype::kInt64: return 8;
    case Dtype::kUint8: return 1;
  }
  return 8;
}

std::string_view dtype_name(Dtype dtype) {
  switch (dtype) {
    case Dtype::kFloat32: return "float32";
    case Dtype::kFloat64: return "float64";
    case Dtype::kInt32: return "int32";
    case Dtype::kInt64: return "int64";
    case Dtype::kUint8: return "uint8";
    case Dtype::kUint64: return "uint64";
    case Dtype::kBool: return "bool";
  }
  return "?";
}

std::string shape_text(const Shape& shape) {
  if (shape.empty()) return "scalar";
  std::string text;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += "x";
    text += shape[i] == kAnyDim ? std::string("*") : std::to_string(shape[i]);
  }
  return text;
}

// ---- Handle ----------------------------------------------------------------------------------

Handle::Handle(Hid id, Kind kind, std::string file, std::string path)
    : id_(id), kind_(kind), file_(std::move(file)), path_(std::move(path)) {}

Handle::Handle(Handle&& other) noexcept
    : id_(std::exchange(other.id_, -1)),
      kind_(other.kind_),
      scratch_(other.scratch_),
      file_(std::move(other.file_)),
      path_(std::move(other.path_)) {}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    if (valid()) {
      try {
        close();
      } catch (const Error&) {
      }
    }
    id_ = std::exchange(other.id_, -1);
    kind_ = other.kind_;
    scratch_ = other.scratch_;
    file_ = std::move(other.file_);
    path_ = std::move(other.path_);
  }
  return *this;
}

Handle::~Handle() {
  if (!valid()) return;
  // a scratch file still open here was abandoned by an error: free its space first, so that
  // HDF5 can flush what it still holds and really close it (retrying a failed H5Fclose crashes)
  if (kind_ == Kind::kFile && scratch_) {
    if (::truncate(file_.c_str(), 0) != 0) {
      // nothing to free; the closes below may fail, and H5dont_atexit keeps the exit clean
    }
    // objects of the file that an error left open (a dataset whose close could not flush its
    // chunks) would keep the file open: close them too
    const ssize_t n = H5Fget_obj_count(id_, H5F_OBJ_DATASET | H5F_OBJ_GROUP | H5F_OBJ_DATATYPE | H5F_OBJ_ATTR);
    if (n > 0) {
      std::vector<hid_t> ids(static_cast<size_t>(n));
      const ssize_t got = H5Fget_obj_ids(id_, H5F_OBJ_DATASET | H5F_OBJ_GROUP | H5F_OBJ_DATATYPE | H5F_OBJ_ATTR, ids.size(), ids.data());
      for (ssize_t k = 0; k < got; ++k) {
        if (H5Iget_type(ids[static_cast<size_t>(k)]) == H5I_ATTR) H5Aclose(ids[static_cast<size_t>(k)]);
        else H5Oclose(ids[static_cast<size_t>(k)]);
      }
    }
    H5Eclear2(H5E_DEFAULT);
  }
  try {
    close();
  } catch (const Error&) {
  }
}

void Handle::close() {
  if (!valid()) return;
  // a scratch file is flushed before it is closed: a full disk fails the flush, which leaves the
  // file open and intact for the destructor's discard, instead of a half-done H5Fclose
  if (kind_ == Kind::kFile && scratch_) ok(H5Fflush(id_, H5F_SCOPE_LOCAL), file_, "flush", path_);
  const hid_t id = std::exchange(id_, -1);
  herr_t status = 0;
  switch (kind_) {
    case Kind::kFile: status = H5Fclose(id); break;
    case Kind::kGroup: status = H5Gclose(id); break;
    case Kind::kDataset: status = H5Dclose(id); break;
    case Kind::kDataspace: status = H5Sclose(id); break;
    case Kind::kDatatype: status = H5Tclose(id); break;
    case Kind::kAttribute: status = H5Aclose(id); break;
    case Kind::kPropertyList: status = H5Pclose(id); break;
  }
  ok(status, file_, "close", path_);
}

// ---- Dataspace, Datatype, PropertyList -------------------------------------------------------

Dataspace Dataspace::scalar() {
  quiet();
  return Dataspace(ok(H5Screate(H5S_SCALAR), "(memory)", "create scalar dataspace", ""), Kind::kDataspace, "(memory)", "");
}

Dataspace Dataspace::simple(const Shape& dims, const Shape& max_dims) {
  quiet();
  const auto d = to_hsize(dims);
  const auto m = to_hsize(max_dims);
  const hid_t id = H5Screate_simple(static_cast<int>(d.size()), d.data(), m.empty() ? nullptr : m.data());
  return Dataspace(ok(id, "(memory)", "create dataspace", shape_text(dims)), Kind::kDataspace, "(memory)", "");
}

Shape Dataspace::dims() const {
  const int rank = ok(H5Sget_simple_extent_ndims(id_), file_, "read rank of", path_);
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  ok(H5Sget_simple_extent_dims(id_, d.data(), nullptr), file_, "read shape of", path_);
  return Shape(d.begin(), d.end());
}

Shape Dataspace::max_dims() const {
  const int rank = ok(H5Sget_simple_extent_ndims(id_), file_, "read rank of", path_);
  std::vector<hsize_t> m(static_cast<std::size_t>(rank));
  ok(H5Sget_simple_extent_dims(id_, nullptr, m.data()), file_, "read maximum shape of", path_);
  return Shape(m.begin(), m.end());
}

Datatype Datatype::of(Dtype dtype) {
  quiet();
  return Datatype(ok(H5Tcopy(native_type(dtype)), "(memory)", "copy datatype", std::string(dtype_name(dtype))),
                  Kind::kDatatype, "(memory)", "");
}

Datatype Datatype::utf8_string() {
  quiet();
  return Datatype(ok(make_vlen_utf8(), "(memory)", "create string datatype", ""), Kind::kDatatype, "(memory)", "");
}

std::optional<Dtype> Datatype::dtype() const {
  const H5T_class_t type_class = H5Tget_class(id_);
  const std::size_t size = H5Tget_size(id_);
  if (type_class == H5T_FLOAT) {
    if (size == 4) return Dtype::kFloat32;
    if (size == 8) return Dtype::kFloat64;
  } else if (type_class == H5T_INTEGER) {
    const H5T_sign_t sign = H5Tget_sign(id_);
    if (sign == H5T_SGN_2 && size == 4) return Dtype::kInt32;
    if (sign == H5T_SGN_2 && size == 8) return Dtype::kInt64;
    if (sign == H5T_SGN_NONE && size == 1) return Dtype::kUint8;
    if (sign == H5T_SGN_NONE && size == 8) return Dtype::kUint64;
  } else if (type_class == H5T_ENUM && size == 1 && H5Tget_nmembers(id_) == 2) {
    // curio's (and h5py's) boolean: members FALSE = 0 and TRUE = 1
    signed char v0 = -1, v1 = -1;
    char* n0 = H5Tget_member_name(id_, 0);
    char* n1 = H5Tget_member_name(id_, 1);
    const bool names = n0 && n1 && std::string_view(n0) == "FALSE" && std::string_view(n1) == "TRUE";
    H5free_memory(n0);
    H5free_memory(n1);
    if (names && H5Tget_member_value(id_, 0, &v0) >= 0 && H5Tget_member_value(id_, 1, &v1) >= 0 && v0 == 0 && v1 == 1)
      return Dtype::kBool;
  }
  return std::nullopt;
}

std::string Datatype::describe() const {
  if (const auto d = dtype()) return std::string(dtype_name(*d));
  const H5T_class_t type_class = H5Tget_class(id_);
  const std::string size = std::to_string(H5Tget_size(id_)) + " bytes";
  switch (type_class) {
    case H5T_INTEGER: return std::string(H5Tget_sign(id_) == H5T_SGN_NONE ? "unsigned" : "signed") + " integer (" + size + ")";
    case H5T_FLOAT: return "float (" + size + ")";
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    case H5T_ARRAY: return "array";
    case H5T_VLEN: return "variable-length sequence";
    default: return "another HDF5 type";
  }
}

PropertyList PropertyList::dataset_create() {
  quiet();
  return PropertyList(ok(H5Pcreate(H5P_DATASET_CREATE), "(memory)", "create dataset property list", ""),
                      Kind::kPropertyList, "(memory)", "");
}

PropertyList PropertyList::file_access() {
  quiet();
  return PropertyList(ok(H5Pcreate(H5P_FILE_ACCESS), "(memory)", "create file access property list", ""),
                      Kind::kPropertyList, "(memory)", "");
}

PropertyList PropertyList::link_create() {
  quiet();
  PropertyList plist(ok(H5Pcreate(H5P_LINK_CREATE), "(memory)", "create link property list", ""),
                     Kind::kPropertyList, "(memory)", "");
  ok(H5Pset_create_intermediate_group(plist.id(), 1), "(memory)", "enable intermediate groups", "");
  return plist;
}

void PropertyList::set_chunk(const Shape& chunk) {
  const auto c = to_hsize(chunk);
  ok(H5Pset_chunk(id_, static_cast<int>(c.size()), c.data()), file_, "set chunk shape " + shape_text(chunk), path_);
}

void PropertyList::set_shuffle() { ok(H5Pset_shuffle(id_), file_, "set shuffle filter", path_); }

void PropertyList::set_deflate(int level) {
  ok(H5Pset_deflate(id_, static_cast<unsigned>(level)), file_, "set gzip filter", path_);
}

void PropertyList::set_fletcher32() { ok(H5Pset_fletcher32(id_), file_, "set fletcher32 filter", path_); }

void PropertyList::set_file_locking(bool use) {
  ok(H5Pset_file_locking(id_, use ? 1 : 0, 1), file_, "set file locking", path_);
}

}  // namespace curio::h5
