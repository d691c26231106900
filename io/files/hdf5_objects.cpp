// HDF5 wrappers (hdf5.hpp), part two: attributes, groups and links, files.
#include <hdf5.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/error.hpp"
#include "io/files/hdf5.hpp"
#include "io/files/hdf5_internal.hpp"

namespace curio::h5 {

using namespace detail;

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

namespace {

// a new scalar attribute of file type `file_type` written from one value of `mem_type`
void write_scalar_attr(hid_t id, const std::string& file, const std::string& path, std::string_view name,
                       hid_t file_type, hid_t mem_type, const void* value) {
  const std::string n(name);
  const Dataspace space = Dataspace::scalar();
  Attribute attr(ok(H5Acreate2(id, n.c_str(), file_type, space.id(), H5P_DEFAULT, H5P_DEFAULT), file,
                    "create attribute '" + n + "' of", path),
                 Kind::kAttribute, file, path + "@" + n);
  ok(H5Awrite(attr.id(), mem_type, value), file, "write attribute '" + n + "' of", path);
}

}  // namespace

void Object::write_int_attr(std::string_view name, std::int64_t value) {
  delete_attr_if_present(name);
  write_scalar_attr(id_, file_, path_, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void Object::write_real_attr(std::string_view name, double value) {
  delete_attr_if_present(name);
  write_scalar_attr(id_, file_, path_, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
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

}  // namespace curio::h5
