#pragma once
// Thin RAII wrappers over the HDF5 C API (the only place in curio that talks to libhdf5; hdf5.h
// itself is included by io/files/hdf5.cpp only). Every failing call throws curio::Error naming the
// file, the object path and the operation, with HDF5's innermost error text appended; HDF5's
// automatic error printing is switched off on each thread before its first call.
//
// Conventions (docs/files.md):
//  - arrays are row-major, shape (rows) or (rows, cols), read back with the same shape by h5py;
//  - string attributes are variable-length UTF-8, so h5py returns `str`;
//  - only numbered API functions are used (H5Dcreate2 ...), so this builds on HDF5 1.10 and 1.14;
//  - files are created with the default (earliest) format, readable by any HDF5 ≥ 1.8 and h5py.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace curio::h5 {

using Hid = std::int64_t;    // hid_t of HDF5 ≥ 1.10 (checked in hdf5.cpp)
using Size = std::uint64_t;  // hsize_t

// element types curio stores; each maps to the native HDF5 type of the same C++ type
// kBool is stored as HDF5's enum over int8 {FALSE = 0, TRUE = 1}, which h5py reads as numpy.bool_
// (the h5py convention); in memory it is one uint8_t (0 or 1) per element
enum class Dtype { kFloat32, kFloat64, kInt32, kInt64, kUint8, kUint64, kBool };

std::string_view dtype_name(Dtype dtype);  // "float32", ...
std::size_t dtype_size(Dtype dtype);        // bytes per element in memory (kBool: 1)

template <class T> constexpr Dtype dtype_of();
template <> constexpr Dtype dtype_of<float>() { return Dtype::kFloat32; }
template <> constexpr Dtype dtype_of<double>() { return Dtype::kFloat64; }
template <> constexpr Dtype dtype_of<std::int32_t>() { return Dtype::kInt32; }
template <> constexpr Dtype dtype_of<std::int64_t>() { return Dtype::kInt64; }
template <> constexpr Dtype dtype_of<std::uint8_t>() { return Dtype::kUint8; }
template <> constexpr Dtype dtype_of<std::uint64_t>() { return Dtype::kUint64; }

// a shape: {rows} or {rows, cols}; kAnyDim in an expected shape matches any extent
using Shape = std::vector<Size>;
inline constexpr Size kAnyDim = ~Size{0} - 1;
std::string shape_text(const Shape& shape);  // "17x256", "scalar" for rank 0

// the kind of object a handle owns; decides which H5?close releases it
enum class Kind { kFile, kGroup, kDataset, kDataspace, kDatatype, kAttribute, kPropertyList };

// move-only owner of one HDF5 id; closes it on destruction (errors on close are swallowed there,
// use close() to see them). `file` and `path` name the object in error messages.
class Handle {
 public:
  Handle() = default;
  Handle(Hid id, Kind kind, std::string file, std::string path);
  Handle(Handle&& other) noexcept;
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();

  Hid id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  // close now and throw if HDF5 reports an error
  void close();

 protected:
  Hid id_ = -1;
  Kind kind_ = Kind::kPropertyList;
  bool scratch_ = false;  // a file: truncate and close again when closing fails (FileOptions::scratch)
  std::string file_;
  std::string path_;
};

// a dataspace: scalar or simple with current (and maximum) dimensions
class Dataspace : public Handle {
 public:
  using Handle::Handle;
  static Dataspace scalar();
  // max_dims empty: fixed size; kUnlimited in max_dims: extendible along that dimension
  static Dataspace simple(const Shape& dims, const Shape& max_dims = {});
  Shape dims() const;
  Shape max_dims() const;
};
inline constexpr Size kUnlimited = ~Size{0};  // H5S_UNLIMITED (checked in hdf5.cpp)

// a datatype: a copy of a native numeric type, or a variable-length UTF-8 string
class Datatype : public Handle {
 public:
  using Handle::Handle;
  static Datatype of(Dtype dtype);
  static Datatype utf8_string();
  // the curio dtype this type stores, or nullopt (strings, compounds, 16-bit ints ...)
  std::optional<Dtype> dtype() const;
  std::string describe() const;  // "float32", "string", "integer (2 bytes, signed)" ...
};

// a property list (dataset creation, file access, link creation)
class PropertyList : public Handle {
 public:
  using Handle::Handle;
  static PropertyList dataset_create();
  static PropertyList file_access();
  static PropertyList link_create();  // with intermediate group creation switched on
  void set_chunk(const Shape& chunk);
  void set_shuffle();
  void set_deflate(int level);
  void set_fletcher32();
  void set_file_locking(bool use);  // H5Pset_file_locking (HDF5 ≥ 1.10.7)
};

// how a dataset is laid out on disk. The default is contiguous and fixed-size, which suits
// small arrays; compressed() is chunking + shuffle + gzip for large ones (replay snapshots).
struct WriteOptions {
  bool chunked = false;
  Size chunk_rows = 0;    // rows per chunk; 0 picks ≈256 KiB per chunk (at least 1 row)
  bool extendible = false;  // unlimited rows (needs chunking; implied)
  bool shuffle = false;
  int gzip_level = -1;    // -1: no compression; 0..9 deflate level
  bool fletcher32 = false;
  static WriteOptions compressed(int level = 1) {
    WriteOptions o;
    o.chunked = true;
    o.shuffle = true;
    o.gzip_level = level;
    return o;
  }
};

class Attribute;
class Group;
class Dataset;

// an object that carries attributes: file (its root group), group or dataset
class Object : public Handle {
 public:
  using Handle::Handle;
  bool has_attr(std::string_view name) const;
  void write_string_attr(std::string_view name, std::string_view value);
  void write_string_list_attr(std::string_view name, const std::vector<std::string>& values);
  void write_int_attr(std::string_view name, std::int64_t value);
  void write_real_attr(std::string_view name, double value);
  // readers check the attribute's kind (string / integer / real) and that it is scalar
  std::string read_string_attr(std::string_view name) const;
  std::vector<std::string> read_string_list_attr(std::string_view name) const;
  std::int64_t read_int_attr(std::string_view name) const;
  double read_real_attr(std::string_view name) const;

 protected:
  Attribute open_attr(std::string_view name) const;
  void delete_attr_if_present(std::string_view name);
};

// an attribute handle (created and read through Object's helpers)
class Attribute : public Handle {
 public:
  using Handle::Handle;
};

// a file or a group: holds groups and datasets, addressed by paths relative to it
class Location : public Object {
 public:
  using Object::Object;
  // true when a link of that name exists (intermediate groups must exist too)
  bool exists(std::string_view path) const;
  bool is_group(std::string_view path) const;
  bool is_dataset(std::string_view path) const;
  Group create_group(std::string_view path);  // intermediate groups are created
  Group open_group(std::string_view path) const;
  // an empty or initial dataset of the given dtype and shape
  Dataset create_dataset(std::string_view path, Dtype dtype, const Shape& shape, const WriteOptions& options = {});
  Dataset open_dataset(std::string_view path) const;
  // remove the link at path (the object's space is not reclaimed until the file is rewritten)
  void remove(std::string_view path);
  // names of the links in the group at path ("." for this one), in name order
  std::vector<std::string> list(std::string_view path = ".") const;
  // a boolean dataset (Dtype::kBool) from 0/1 bytes, and its read-back as 0/1 bytes
  Dataset write_bool(std::string_view path, std::span<const std::uint8_t> data, const Shape& shape,
                     const WriteOptions& options = {});
  std::vector<std::uint8_t> read_bool(std::string_view path, const Shape& expected_shape = {}) const;
  // absolute path of a child, for messages: "/algo" + "actor/W0" -> "/algo/actor/W0"
  std::string child_path(std::string_view path) const;

  // write a whole 1-D or 2-D array in one call (creates the dataset; fails if it exists)
  template <class T>
  Dataset write(std::string_view path, std::span<const T> data, const Shape& shape, const WriteOptions& options = {});
  // read a whole dataset after checking its dtype and, when given, its shape
  template <class T>
  std::vector<T> read(std::string_view path, const Shape& expected_shape = {}) const;
};

// an open HDF5 file; closes on destruction
struct FileOptions {
  // file locking (flock) by HDF5 1.10: nullopt keeps the library default (which honours the
  // HDF5_USE_FILE_LOCKING environment variable); false lets readers open a file a writer holds
  std::optional<bool> locking;
  // create only: bytes reserved at the start of the file, which HDF5 skips (0 or a power of two
  // >= 512). curio keeps the file's checksum there (io/files/checksum.hpp)
  Size userblock = 0;
  // create only: a temporary file its writer removes when writing fails. When closing it fails
  // (a full disk: HDF5 cannot flush its metadata and keeps the file open, and the library's exit
  // handler later crashed closing it), the file is truncated to free its space and closed again,
  // so that no handle outlives the error
  bool scratch = false;
};

class File : public Location {
 public:
  using Location::Location;
  // create, truncating an existing file
  static File create(const std::string& path, const FileOptions& options = {});
  // open an existing file; a missing file or one that is not HDF5 throws naming the file
  static File open_read(const std::string& path, const FileOptions& options = {});
  static File open_rw(const std::string& path, const FileOptions& options = {});
  // H5Fflush: metadata and raw data go to the OS (no fsync)
  void flush();
};

// HDF5 files this process has open (H5Fget_obj_count over all files): zero after every error
// path of io/ has run
long open_file_count();

class Group : public Location {
 public:
  using Location::Location;
};

class Dataset : public Object {
 public:
  using Object::Object;
  Datatype datatype() const;
  Dataspace dataspace() const;
  Shape shape() const;
  std::size_t rank() const { return shape().size(); }
  // the stored element type (throws naming the dataset when it is not one of curio's dtypes)
  Dtype dtype() const;
  // throw "file F: dataset P has shape AxB, expected CxD" / "... has dtype X, expected Y"
  void check(Dtype dtype, const Shape& expected_shape = {}) const;
  // change the extent (rows of an extendible dataset; other dims unchanged)
  void resize_rows(Size rows);
  // write / read `rows` rows starting at row `first` (the row width is the product of the
  // other dimensions); the buffer holds rows x width elements
  template <class T> void write_rows(Size first, std::span<const T> data);
  template <class T> std::vector<T> read_rows(Size first, Size rows) const;
  // grow by data.size() / width rows and write them at the end
  template <class T> void append_rows(std::span<const T> data);
  // whole-dataset write and read (read checks the dtype)
  template <class T> void write_all(std::span<const T> data);
  template <class T> std::vector<T> read_all() const;

  // untyped forms behind the templates; `count` is the number of elements in the buffer, which
  // must be a whole number of rows (write_all: exactly the dataset's element count)
  void write_rows_raw(Size first, Size count, Dtype dtype, const void* data);
  void read_rows_raw(Size first, Size rows, Dtype dtype, void* data) const;
  void append_rows_raw(Size count, Dtype dtype, const void* data);
  void write_all_raw(Size count, Dtype dtype, const void* data);
  void read_all_raw(Dtype dtype, void* data) const;
  Size row_width() const;      // product of the dims after the first (1 for rank 0 and 1)
  Size element_count() const;  // product of all dims (1 for rank 0)
};

// root attributes every curio file carries (docs/files.md)
struct RootStamp {
  std::string format;              // "curio.curves", "curio.checkpoint", ...
  std::int64_t schema_version = 1;
  std::string curio_version;       // empty: this build's version
  std::string mujoco_version;      // given by the caller, so io/hdf5 does not depend on MuJoCo
  std::string created_utc;         // empty: now, ISO 8601 "2024-05-01T12:00:00Z"
  std::string config;              // the resolved configuration text (TOML)
};
void stamp_root(File& file, const RootStamp& stamp);
RootStamp read_root_stamp(const File& file);
// check `format` and that schema_version is in [1, max_schema_version]; throws naming the file
void expect_format(const File& file, std::string_view format, std::int64_t max_schema_version);
std::string utc_now_iso8601();
std::string_view curio_version();  // this build's version (from CMake's project version)

// ---- template definitions ------------------------------------------------------------------

template <class T>
Dataset Location::write(std::string_view path, std::span<const T> data, const Shape& shape, const WriteOptions& options) {
  Dataset ds = create_dataset(path, dtype_of<T>(), shape, options);
  ds.write_all<T>(data);
  return ds;
}

template <class T>
std::vector<T> Location::read(std::string_view path, const Shape& expected_shape) const {
  Dataset ds = open_dataset(path);
  ds.check(dtype_of<T>(), expected_shape);
  return ds.read_all<T>();
}

template <class T> void Dataset::write_rows(Size first, std::span<const T> data) {
  write_rows_raw(first, data.size(), dtype_of<T>(), data.data());
}

template <class T> std::vector<T> Dataset::read_rows(Size first, Size rows) const {
  std::vector<T> out(rows * row_width());
  read_rows_raw(first, rows, dtype_of<T>(), out.data());
  return out;
}

template <class T> void Dataset::append_rows(std::span<const T> data) {
  append_rows_raw(data.size(), dtype_of<T>(), data.data());
}

template <class T> void Dataset::write_all(std::span<const T> data) {
  write_all_raw(data.size(), dtype_of<T>(), data.data());
}

template <class T> std::vector<T> Dataset::read_all() const {
  check(dtype_of<T>());
  std::vector<T> out(element_count());
  read_all_raw(dtype_of<T>(), out.data());
  return out;
}

// Run `read` (a full read of the HDF5 file `path` by one of curio's readers) once in a child
// process first. libhdf5 (1.10.8) can crash or loop forever on a damaged file (found by
// tests/fuzz: a corrupt global heap under a variable-length string attribute segfaults
// H5HG_read, others spin in H5HG__protect). curves.h5 and replay snapshots cannot carry a seal;
// a sealed file (checkpoint, policy.h5) gets here only with a valid seal, i.e. forged. A child
// that dies by a signal or does not finish within `seconds` makes this throw curio::Error naming
// the file; otherwise the caller reads in-process (the child's curio::Error, if any, is thrown
// again there, with its message). A child killed by SIGKILL that this function did not send (the
// out-of-memory killer) leaves the decision to the in-process read. The child writes only its own
// copy-on-write pages. CURIO_HDF5_CHILD_SECONDS overrides `seconds` (the fuzz targets).
void read_in_child_first(const std::string& path, const std::function<void()>& read, unsigned seconds = 60);


}  // namespace curio::h5
