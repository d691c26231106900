// RAII wrappers over the HDF5 C API: handles, typed array and attribute helpers, root stamps.
// Each failing HDF5 call becomes a curio::Error "file F: <operation> <object> failed: <HDF5's
// innermost error text>"; the automatic error printer is switched off per thread (HDF5 keeps
// its error stacks per thread in a thread-safe build).
#include "io/files/hdf5.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <hdf5.h>

#if defined(__SANITIZE_ADDRESS__)
#define CURIO_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CURIO_SANITIZED 1
#endif
#endif
#ifdef CURIO_SANITIZED
#include <sanitizer/common_interface_defs.h>
#endif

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

#ifndef CURIO_VERSION
#define CURIO_VERSION "unknown"
#endif

namespace curio::h5 {

static_assert(std::is_same_v<Hid, hid_t>, "hid_t is a 64-bit integer in HDF5 >= 1.10");
static_assert(sizeof(Size) == sizeof(hsize_t));
static_assert(kUnlimited == static_cast<Size>(H5S_UNLIMITED));

namespace {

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

[[noreturn]] void fail(const std::string& file, std::string_view operation, const std::string& object,
                       const std::string& system = "") {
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
template <class T>
T ok(T result, const std::string& file, std::string_view operation, const std::string& object) {
  if (result < 0) fail(file, operation, object);
  return result;
}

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

}  // namespace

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

// ---- Object: attributes ----------------------------------------------------------------------

bool Object::has_attr(std::string_view name) const {
  const std::string n(name);
  return ok(H5Aexists(id_, n.c_str()), file_, "look up attribute '" + n + "' of", path_) > 0;
}

Attribute Object::open_attr(std::string_view name) const {
  const std::string n(name);
  if (!has_attr(name)) throw Error("file " + file_ + ": " + path_ + " has no attribute '" + n + "'");
  return Attribute(ok(H5Aopen(id_, n.c_str(), H5P_DEFAULT), file_, "open attribute '" + n + "' of", path_),
                   Kind::kAttribute, file_, path_ + "@" + n);
}

void Object::delete_attr_if_present(std::string_view name) {
  if (!has_attr(name)) return;
  const std::string n(name);
  ok(H5Adelete(id_, n.c_str()), file_, "delete attribute '" + n + "' of", path_);
}

void Object::write_string_attr(std::string_view name, std::string_view value) {
  delete_attr_if_present(name);
  const std::string n(name);
  const std::string v(value);
  const Datatype type = Datatype::utf8_string();
  const Dataspace space = Dataspace::scalar();
  Attribute attr(ok(H5Acreate2(id_, n.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), file_,
                       "create attribute '" + n + "' of", path_),
                 Kind::kAttribute, file_, path_ + "@" + n);
  const char* data = v.c_str();
  ok(H5Awrite(attr.id(), type.id(), &data), file_, "write attribute '" + n + "' of", path_);
}

void Object::write_string_list_attr(std::string_view name, const std::vector<std::string>& values) {
  delete_attr_if_present(name);
  const std::string n(name);
  const Datatype type = Datatype::utf8_string();
  const Dataspace space = Dataspace::simple({values.size()});
  Attribute attr(ok(H5Acreate2(id_, n.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT), file_,
                       "create attribute '" + n + "' of", path_),
                 Kind::kAttribute, file_, path_ + "@" + n);
  if (values.empty()) return;
  std::vector<const char*> pointers;
  pointers.reserve(values.size());
  for (const std::string& v : values) pointers.push_back(v.c_str());
  ok(H5Awrite(attr.id(), type.id(), pointers.data()), file_, "write attribute '" + n + "' of", path_);
}

void Object::write_int_attr(std::string_view name, std::int64_t value) {
  delete_attr_if_present(name);
  const std::string n(name);
  const Dataspace space = Dataspace::scalar();
  Attribute attr(ok(H5Acreate2(id_, n.c_str(), H5T_STD_I64LE, space.id(), H5P_DEFAULT, H5P_DEFAULT), file_,
                       "create attribute '" + n + "' of", path_),
                 Kind::kAttribute, file_, path_ + "@" + n);
  ok(H5Awrite(attr.id(), H5T_NATIVE_INT64, &value), file_, "write attribute '" + n + "' of", path_);
}

void Object::write_real_attr(std::string_view name, double value) {
  delete_attr_if_present(name);
  const std::string n(name);
  const Dataspace space = Dataspace::scalar();
  Attribute attr(ok(H5Acreate2(id_, n.c_str(), H5T_IEEE_F64LE, space.id(), H5P_DEFAULT, H5P_DEFAULT), file_,
                       "create attribute '" + n + "' of", path_),
                 Kind::kAttribute, file_, path_ + "@" + n);
  ok(H5Awrite(attr.id(), H5T_NATIVE_DOUBLE, &value), file_, "write attribute '" + n + "' of", path_);
}

namespace {

// the attribute's type class and element count, checked against what the reader wants
struct AttrShape {
  H5T_class_t type_class;
  hssize_t count;
};

AttrShape attr_shape(const Attribute& attr) {
  const Datatype type(ok(H5Aget_type(attr.id()), attr.file(), "read type of attribute", attr.path()), Kind::kDatatype,
                      attr.file(), attr.path());
  const Dataspace space(ok(H5Aget_space(attr.id()), attr.file(), "read dataspace of attribute", attr.path()),
                        Kind::kDataspace, attr.file(), attr.path());
  const H5S_class_t space_class = H5Sget_simple_extent_type(space.id());
  const hssize_t count = space_class == H5S_NULL ? 0 : H5Sget_simple_extent_npoints(space.id());
  return {H5Tget_class(type.id()), count};
}

void expect_scalar_attr(const Attribute& attr, const AttrShape& shape, H5T_class_t want, H5T_class_t also,
                        std::string_view kind) {
  if (shape.type_class != want && shape.type_class != also)
    throw Error("file " + attr.file() + ": attribute " + attr.path() + " is not " + std::string(kind));
  if (shape.count != 1)
    throw Error("file " + attr.file() + ": attribute " + attr.path() + " has " + std::to_string(shape.count) +
                " elements, expected a scalar");
}

// read string elements of a string attribute (variable or fixed length)
std::vector<std::string> read_strings(const Attribute& attr, hssize_t count) {
  const Datatype file_type(ok(H5Aget_type(attr.id()), attr.file(), "read type of attribute", attr.path()),
                           Kind::kDatatype, attr.file(), attr.path());
  std::vector<std::string> out;
  if (count == 0) return out;
  const htri_t is_vlen = ok(H5Tis_variable_str(file_type.id()), attr.file(), "inspect attribute", attr.path());
  if (is_vlen > 0) {
    const Datatype mem = Datatype::utf8_string();
    std::vector<char*> pointers(static_cast<std::size_t>(count), nullptr);
    ok(H5Aread(attr.id(), mem.id(), pointers.data()), attr.file(), "read attribute", attr.path());
    for (char* p : pointers) {
      out.emplace_back(p != nullptr ? p : "");
      if (p != nullptr) H5free_memory(p);
    }
    return out;
  }
  // fixed length: read raw bytes, strip the padding
  const std::size_t size = H5Tget_size(file_type.id());
  const Datatype mem(ok(H5Tcopy(H5T_C_S1), attr.file(), "copy string type", attr.path()), Kind::kDatatype, attr.file(),
                     attr.path());
  ok(H5Tset_size(mem.id(), size), attr.file(), "size string type", attr.path());
  std::vector<char> bytes(size * static_cast<std::size_t>(count));
  ok(H5Aread(attr.id(), mem.id(), bytes.data()), attr.file(), "read attribute", attr.path());
  for (hssize_t i = 0; i < count; ++i) {
    std::string s(bytes.data() + static_cast<std::size_t>(i) * size, size);
    s.erase(s.find_last_not_of('\0') + 1);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

std::string Object::read_string_attr(std::string_view name) const {
  const Attribute attr = open_attr(name);
  const AttrShape shape = attr_shape(attr);
  expect_scalar_attr(attr, shape, H5T_STRING, H5T_STRING, "a string");
  return read_strings(attr, 1).front();
}

std::vector<std::string> Object::read_string_list_attr(std::string_view name) const {
  const Attribute attr = open_attr(name);
  const AttrShape shape = attr_shape(attr);
  if (shape.type_class != H5T_STRING)
    throw Error("file " + file_ + ": attribute " + attr.path() + " is not a list of strings");
  return read_strings(attr, shape.count);
}

std::int64_t Object::read_int_attr(std::string_view name) const {
  const Attribute attr = open_attr(name);
  expect_scalar_attr(attr, attr_shape(attr), H5T_INTEGER, H5T_INTEGER, "an integer");
  std::int64_t value = 0;
  ok(H5Aread(attr.id(), H5T_NATIVE_INT64, &value), file_, "read attribute", attr.path());
  return value;
}

double Object::read_real_attr(std::string_view name) const {
  const Attribute attr = open_attr(name);
  expect_scalar_attr(attr, attr_shape(attr), H5T_FLOAT, H5T_INTEGER, "a number");
  double value = 0;
  ok(H5Aread(attr.id(), H5T_NATIVE_DOUBLE, &value), file_, "read attribute", attr.path());
  return value;
}

// ---- Location: groups and datasets -----------------------------------------------------------

std::string Location::child_path(std::string_view path) const {
  if (!path.empty() && path.front() == '/') return std::string(path);
  if (path_ == "/" || path_.empty()) return "/" + std::string(path);
  return path_ + "/" + std::string(path);
}

bool Location::exists(std::string_view path) const {
  // H5Lexists needs every intermediate link to exist, so walk the path one component at a time
  std::string prefix = path.starts_with('/') ? "/" : "";
  std::string_view rest = path;
  while (!rest.empty() && rest.front() == '/') rest.remove_prefix(1);
  if (rest.empty()) return true;
  while (!rest.empty()) {
    const std::size_t slash = rest.find('/');
    const std::string_view part = rest.substr(0, slash);
    if (!part.empty()) {
      if (!prefix.empty() && prefix.back() != '/') prefix += "/";
      prefix += std::string(part);
      const htri_t found = H5Lexists(id_, prefix.c_str(), H5P_DEFAULT);
      if (found < 0) fail(file_, "look up", child_path(prefix));
      if (found == 0) return false;
    }
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
  }
  return true;
}

namespace {

H5I_type_t object_type(const Location& loc, std::string_view path) {
  if (!loc.exists(path)) return H5I_BADID;
  const std::string p(path);
  const hid_t object = H5Oopen(loc.id(), p.c_str(), H5P_DEFAULT);
  if (object < 0) fail(loc.file(), "open object", loc.child_path(path));
  const H5I_type_t type = H5Iget_type(object);
  H5Oclose(object);
  return type;
}

}  // namespace

bool Location::is_group(std::string_view path) const { return object_type(*this, path) == H5I_GROUP; }

bool Location::is_dataset(std::string_view path) const { return object_type(*this, path) == H5I_DATASET; }

Group Location::create_group(std::string_view path) {
  const std::string p(path);
  const std::string full = child_path(path);
  const PropertyList lcpl = PropertyList::link_create();
  return Group(ok(H5Gcreate2(id_, p.c_str(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT), file_, "create group", full),
               Kind::kGroup, file_, full);
}

Group Location::open_group(std::string_view path) const {
  const std::string full = child_path(path);
  if (!exists(path)) throw Error("file " + file_ + ": group " + full + " is missing");
  const std::string p(path);
  return Group(ok(H5Gopen2(id_, p.c_str(), H5P_DEFAULT), file_, "open group", full), Kind::kGroup, file_, full);
}

Dataset Location::create_dataset(std::string_view path, Dtype dtype, const Shape& shape, const WriteOptions& options) {
  const std::string p(path);
  const std::string full = child_path(path);
  if (shape.size() > 2) throw Error("file " + file_ + ": dataset " + full + ": rank " + std::to_string(shape.size()) +
                                    " is not supported (1-D or 2-D arrays, or a scalar)");

  // dataspace: fixed, or unlimited along the rows
  const bool chunked = !shape.empty() && (options.chunked || options.extendible || options.shuffle ||
                                          options.gzip_level >= 0 || options.fletcher32);
  Shape max_dims;
  if (options.extendible && !shape.empty()) {
    max_dims = shape;
    max_dims[0] = kUnlimited;
  }
  const Dataspace space = shape.empty() ? Dataspace::scalar() : Dataspace::simple(shape, max_dims);

  // creation properties: chunk rows (≈256 KiB per chunk), then the filters (Fletcher32, shuffle,
  // gzip: h5py reads any order)
  PropertyList dcpl = PropertyList::dataset_create();
  Size width = 1;
  for (std::size_t i = 1; i < shape.size(); ++i) width *= shape[i];
  const bool can_chunk = chunked && width > 0 && (options.extendible || shape[0] > 0);
  if (can_chunk) {
    Size rows = options.chunk_rows;
    if (rows == 0) rows = std::max<Size>(1, (256 * 1024) / (width * dtype_size(dtype)));
    if (!options.extendible) rows = std::min(rows, shape[0]);
    Shape chunk = shape;
    chunk[0] = rows;
    dcpl.set_chunk(chunk);
    if (options.fletcher32) dcpl.set_fletcher32();
    if (options.shuffle) dcpl.set_shuffle();
    if (options.gzip_level >= 0) dcpl.set_deflate(options.gzip_level);
  }

  const PropertyList lcpl = PropertyList::link_create();
  const hid_t file_type = native_type(dtype);
  return Dataset(ok(H5Dcreate2(id_, p.c_str(), file_type, space.id(), lcpl.id(), dcpl.id(), H5P_DEFAULT), file_,
                       "create dataset", full),
                 Kind::kDataset, file_, full);
}

void Location::remove(std::string_view path) {
  const std::string p(path);
  ok(H5Ldelete(id_, p.c_str(), H5P_DEFAULT), file_, "remove", child_path(path));
}

std::vector<std::string> Location::list(std::string_view path) const {
  const std::string p(path);
  const std::string full = path == "." ? path_ : child_path(path);
  H5G_info_t info;
  ok(H5Gget_info_by_name(id_, p.c_str(), &info, H5P_DEFAULT), file_, "list group", full);
  std::vector<std::string> names;
  names.reserve(info.nlinks);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t n = H5Lget_name_by_idx(id_, p.c_str(), H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) fail(file_, "read a link name of", full);
    std::string name(static_cast<std::size_t>(n), '\0');
    if (H5Lget_name_by_idx(id_, p.c_str(), H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT) < 0)
      fail(file_, "read a link name of", full);
    names.push_back(std::move(name));
  }
  return names;
}

Dataset Location::write_bool(std::string_view path, std::span<const std::uint8_t> data, const Shape& shape,
                             const WriteOptions& options) {
  for (std::uint8_t v : data)
    if (v > 1) throw Error("file " + file_ + ": dataset " + child_path(path) + ": boolean values must be 0 or 1");
  Dataset ds = create_dataset(path, Dtype::kBool, shape, options);
  ds.write_all_raw(data.size(), Dtype::kBool, data.data());
  return ds;
}

std::vector<std::uint8_t> Location::read_bool(std::string_view path, const Shape& expected_shape) const {
  Dataset ds = open_dataset(path);
  ds.check(Dtype::kBool, expected_shape);
  std::vector<std::uint8_t> out(ds.element_count());
  ds.read_all_raw(Dtype::kBool, out.data());
  return out;
}

Dataset Location::open_dataset(std::string_view path) const {
  const std::string full = child_path(path);
  if (!exists(path)) throw Error("file " + file_ + ": dataset " + full + " is missing");
  const std::string p(path);
  return Dataset(ok(H5Dopen2(id_, p.c_str(), H5P_DEFAULT), file_, "open dataset", full), Kind::kDataset, file_, full);
}

// ---- File ------------------------------------------------------------------------------------

namespace {

PropertyList make_fapl(const FileOptions& options) {
  PropertyList fapl = PropertyList::file_access();
  if (options.locking.has_value()) fapl.set_file_locking(*options.locking);
  return fapl;
}

File open_existing(const std::string& path, unsigned flags, const FileOptions& options, std::string_view mode) {
  quiet();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error("file " + path + ": does not exist");
  if (std::filesystem::is_directory(path, ec)) throw Error("file " + path + ": is a directory, not an HDF5 file");
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  if (is_hdf5 == 0) {
    H5Eclear2(H5E_DEFAULT);
    throw Error("file " + path + ": is not an HDF5 file (no HDF5 signature found)");
  }
  if (is_hdf5 < 0) fail(path, "inspect", "");
  const PropertyList fapl = make_fapl(options);
  const hid_t id = H5Fopen(path.c_str(), flags, fapl.id());
  if (id < 0) fail(path, "open (" + std::string(mode) + ")", "");
  return File(id, Kind::kFile, path, "/");
}

}  // namespace

File File::create(const std::string& path, const FileOptions& options) {
  quiet();
  const PropertyList fapl = make_fapl(options);
  const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  if (fcpl < 0) fail(path, "create file creation properties for", "");
  if (options.userblock > 0 && H5Pset_userblock(fcpl, options.userblock) < 0) {
    H5Pclose(fcpl);
    fail(path, "set a user block of " + std::to_string(options.userblock) + " bytes for", "");
  }
  errno = 0;
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl.id());
  const int create_errno = errno;
  H5Pclose(fcpl);
  // HDF5's message for a failed create may lack the system's reason (the first superblock write)
  if (id < 0 && create_errno != 0)
    fail(path, "create", "", std::string("errno = ") + std::to_string(create_errno) + ", " + std::strerror(create_errno));
  if (id < 0) fail(path, "create", "");
  File f(id, Kind::kFile, path, "/");
  f.scratch_ = options.scratch;
  return f;
}

long open_file_count() {
  quiet();
  return static_cast<long>(H5Fget_obj_count(static_cast<hid_t>(H5F_OBJ_ALL), H5F_OBJ_FILE));
}

File File::open_read(const std::string& path, const FileOptions& options) {
  return open_existing(path, H5F_ACC_RDONLY, options, "read-only");
}

File File::open_rw(const std::string& path, const FileOptions& options) {
  return open_existing(path, H5F_ACC_RDWR, options, "read-write");
}

void File::flush() { ok(H5Fflush(id_, H5F_SCOPE_LOCAL), file_, "flush", ""); }

// ---- Dataset ---------------------------------------------------------------------------------

Datatype Dataset::datatype() const {
  return Datatype(ok(H5Dget_type(id_), file_, "read type of dataset", path_), Kind::kDatatype, file_, path_);
}

Dataspace Dataset::dataspace() const {
  return Dataspace(ok(H5Dget_space(id_), file_, "read dataspace of dataset", path_), Kind::kDataspace, file_, path_);
}

Shape Dataset::shape() const { return dataspace().dims(); }

Dtype Dataset::dtype() const {
  const Datatype type = datatype();
  const auto d = type.dtype();
  if (!d) throw Error("file " + file_ + ": dataset " + path_ + " has dtype " + type.describe() + ", which curio does not read");
  return *d;
}

void Dataset::check(Dtype want, const Shape& expected_shape) const {
  // dtype first, then rank and extents (kAnyDim matches any extent)
  const Datatype type = datatype();
  const auto have = type.dtype();
  if (!have || *have != want)
    throw Error("file " + file_ + ": dataset " + path_ + " has dtype " + type.describe() + ", expected " +
                std::string(dtype_name(want)));
  if (expected_shape.empty()) return;
  const Shape dims = shape();
  bool same = dims.size() == expected_shape.size();
  for (std::size_t i = 0; same && i < dims.size(); ++i) same = expected_shape[i] == kAnyDim || dims[i] == expected_shape[i];
  if (!same)
    throw Error("file " + file_ + ": dataset " + path_ + " has shape " + shape_text(dims) + ", expected " +
                shape_text(expected_shape));
}

Size Dataset::row_width() const {
  const Shape dims = shape();
  Size width = 1;
  for (std::size_t i = 1; i < dims.size(); ++i) width *= dims[i];
  return width;
}

Size Dataset::element_count() const {
  Size count = 1;
  for (Size d : shape()) count *= d;
  return count;
}

void Dataset::resize_rows(Size rows) {
  Shape dims = shape();
  if (dims.empty()) throw Error("file " + file_ + ": dataset " + path_ + " is a scalar and cannot be resized");
  dims[0] = rows;
  const auto d = to_hsize(dims);
  ok(H5Dset_extent(id_, d.data()), file_, "resize to " + shape_text(dims), object_label("dataset", path_));
}

void Dataset::write_rows_raw(Size first, Size count, Dtype dtype, const void* data) {
  const Shape dims = shape();
  const hid_t mem_type = native_type(dtype);
  // a scalar: the whole dataset
  if (dims.empty()) {
    if (first != 0 || count != 1)
      throw Error("file " + file_ + ": dataset " + path_ + " is a scalar; got " + std::to_string(count) + " values");
    ok(H5Dwrite(id_, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), file_, "write", object_label("dataset", path_));
    return;
  }
  // rows [first, first + rows) through a hyperslab of the file space
  const Size width = row_width();
  const Size rows = width == 0 ? 0 : count / width;
  if (width * rows != count || first + rows > dims[0])
    throw Error("file " + file_ + ": dataset " + path_ + " has shape " + shape_text(dims) + "; cannot write " +
                std::to_string(count) + " values at row " + std::to_string(first));
  if (rows == 0) return;
  Shape start(dims.size(), 0);
  start[0] = first;
  Shape extent = dims;
  extent[0] = rows;
  const Dataspace file_space = dataspace();
  const auto s = to_hsize(start);
  const auto e = to_hsize(extent);
  ok(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, s.data(), nullptr, e.data(), nullptr), file_,
            "select rows of", object_label("dataset", path_));
  const Dataspace mem_space = Dataspace::simple(extent);
  ok(H5Dwrite(id_, mem_type, mem_space.id(), file_space.id(), H5P_DEFAULT, data), file_, "write",
            object_label("dataset", path_));
}

void Dataset::read_rows_raw(Size first, Size rows, Dtype dtype, void* data) const {
  const Shape dims = shape();
  const hid_t mem_type = native_type(dtype);
  if (dims.empty()) {
    if (first != 0 || rows != 1) throw Error("file " + file_ + ": dataset " + path_ + " is a scalar");
    ok(H5Dread(id_, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), file_, "read", object_label("dataset", path_));
    return;
  }
  if (first + rows > dims[0])
    throw Error("file " + file_ + ": dataset " + path_ + " has " + std::to_string(dims[0]) + " rows; cannot read rows " +
                std::to_string(first) + ".." + std::to_string(first + rows));
  if (rows == 0 || row_width() == 0) return;
  Shape start(dims.size(), 0);
  start[0] = first;
  Shape extent = dims;
  extent[0] = rows;
  const Dataspace file_space = dataspace();
  const auto s = to_hsize(start);
  const auto e = to_hsize(extent);
  ok(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, s.data(), nullptr, e.data(), nullptr), file_,
            "select rows of", object_label("dataset", path_));
  const Dataspace mem_space = Dataspace::simple(extent);
  ok(H5Dread(id_, mem_type, mem_space.id(), file_space.id(), H5P_DEFAULT, data), file_, "read",
            object_label("dataset", path_));
}

void Dataset::append_rows_raw(Size count, Dtype dtype, const void* data) {
  const Shape dims = shape();
  if (dims.empty()) throw Error("file " + file_ + ": dataset " + path_ + " is a scalar and cannot be appended to");
  const Size width = row_width();
  const Size rows = width == 0 ? 0 : count / width;
  if (width * rows != count)
    throw Error("file " + file_ + ": dataset " + path_ + ": " + std::to_string(count) + " values are not whole rows of " +
                std::to_string(width));
  if (rows == 0) return;
  resize_rows(dims[0] + rows);
  write_rows_raw(dims[0], count, dtype, data);
}

void Dataset::write_all_raw(Size count, Dtype dtype, const void* data) {
  const Size total = element_count();
  if (count != total)
    throw Error("file " + file_ + ": dataset " + path_ + " has shape " + shape_text(shape()) + " (" +
                std::to_string(total) + " values); got " + std::to_string(count) + " values");
  write_rows_raw(0, count, dtype, data);
}

void Dataset::read_all_raw(Dtype dtype, void* data) const {
  const Shape dims = shape();
  read_rows_raw(0, dims.empty() ? 1 : dims[0], dtype, data);
}

// ---- root stamp ------------------------------------------------------------------------------

std::string_view curio_version() { return CURIO_VERSION; }

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

void stamp_root(File& file, const RootStamp& stamp) {
  file.write_string_attr("format", stamp.format);
  file.write_int_attr("schema_version", stamp.schema_version);
  file.write_string_attr("curio_version", stamp.curio_version.empty() ? std::string(curio_version()) : stamp.curio_version);
  file.write_string_attr("mujoco_version", stamp.mujoco_version);
  file.write_string_attr("created_utc", stamp.created_utc.empty() ? utc_now_iso8601() : stamp.created_utc);
  file.write_string_attr("config", stamp.config);
}

RootStamp read_root_stamp(const File& file) {
  for (const char* name : {"format", "schema_version", "curio_version", "mujoco_version", "created_utc", "config"})
    if (!file.has_attr(name))
      throw Error("file " + file.file() + ": root attribute '" + name + "' is missing (not a curio file?)");
  RootStamp stamp;
  stamp.format = file.read_string_attr("format");
  stamp.schema_version = file.read_int_attr("schema_version");
  stamp.curio_version = file.read_string_attr("curio_version");
  stamp.mujoco_version = file.read_string_attr("mujoco_version");
  stamp.created_utc = file.read_string_attr("created_utc");
  stamp.config = file.read_string_attr("config");
  return stamp;
}

void expect_format(const File& file, std::string_view format, std::int64_t max_schema_version) {
  if (!file.has_attr("format"))
    throw Error("file " + file.file() + ": root attribute 'format' is missing, expected '" + std::string(format) +
                "' (not a curio file?)");
  const std::string have = file.read_string_attr("format");
  if (have != format)
    throw Error("file " + file.file() + ": format is '" + have + "', expected '" + std::string(format) + "'");
  if (!file.has_attr("schema_version")) throw Error("file " + file.file() + ": root attribute 'schema_version' is missing");
  const std::int64_t version = file.read_int_attr("schema_version");
  if (version < 1 || version > max_schema_version)
    throw Error("file " + file.file() + ": schema_version " + std::to_string(version) +
                " is not supported by this build (1.." + std::to_string(max_schema_version) + ")");
}

void read_in_child_first(const std::string& path, const std::function<void()>& read, unsigned seconds) {
  std::fflush(nullptr);
  if (const char* env = std::getenv("CURIO_HDF5_CHILD_SECONDS")) seconds = static_cast<unsigned>(std::atoi(env));
  if (seconds == 0) seconds = 1;
  const pid_t pid = ::fork();
  if (pid < 0) return;  // no child to spare: read in-process as before
  if (pid == 0) {
#ifdef CURIO_SANITIZED
    // a crash here is the file's, answered by the parent as a named error: no death callback
    // (libFuzzer's would record the input as a crash of the target)
    __sanitizer_set_death_callback(nullptr);
#endif
    // SIGALRM ends a read that loops: with its default action, whatever handler or mask the
    // parent had (libFuzzer installs one)
    std::signal(SIGALRM, SIG_DFL);
    sigset_t alarm_set;
    sigemptyset(&alarm_set);
    sigaddset(&alarm_set, SIGALRM);
    sigprocmask(SIG_UNBLOCK, &alarm_set, nullptr);
    ::alarm(seconds);
    try {
      read();
      ::_exit(0);
    } catch (const Error&) {
      ::_exit(2);
    } catch (...) {
      ::_exit(3);
    }
  }
  // the parent's own deadline too (a child that blocks SIGALRM after all): twice the child's
  int status = 0;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2 * seconds + 1);
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return;  // not our child to wait for (SIGCHLD ignored): read in-process
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      timed_out = true;  // reported as the time limit below
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // 0: read; 2: a curio::Error, which the in-process read throws again with its message. Any
  // other end is libhdf5's (a signal; under AddressSanitizer a crash exits 1)
  if (WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 2)) return;
  if (WIFEXITED(status))
    throw Error("file " + path + ": damaged: libhdf5 failed reading it (exit " + std::to_string(WEXITSTATUS(status)) + ")");
  const int sig = WTERMSIG(status);
  // SIGKILL that is not ours: the kernel's out-of-memory killer (the child's copy of a large
  // checkpoint's buffers), not the file: the in-process read decides
  if (sig == SIGKILL && !timed_out) {
    std::fprintf(stderr, "curio: note: the check of %s in a child process was killed (out of memory?); reading it directly\n",
                 path.c_str());
    return;
  }
  if (timed_out || sig == SIGALRM)
    throw Error("file " + path + ": damaged: libhdf5 did not finish reading it within " + std::to_string(seconds) + " s");
  throw Error("file " + path + ": damaged: libhdf5 crashed reading it (" + std::string(strsignal(sig)) + ")");
}



}  // namespace curio::h5
