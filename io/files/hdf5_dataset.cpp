// HDF5 wrappers (hdf5.hpp), part three: datasets (typed, checked reads and writes of whole
// arrays and row ranges) and the root stamp every curio file carries.
#include <hdf5.h>

#include <cstring>
#include <ctime>
#include <string>
#include <utility>
#include <vector>

#include "engine/error.hpp"
#include "io/files/hdf5.hpp"
#include "io/files/hdf5_internal.hpp"

#ifndef CURIO_VERSION
#define CURIO_VERSION "unknown"
#endif

namespace curio::h5 {

using namespace detail;

namespace {

// the file dataspace of ds with rows [first, first + rows) selected, and the memory dataspace of
// those rows
std::pair<Dataspace, Dataspace> row_spaces(const Dataset& ds, const Shape& dims, Size first, Size rows) {
  Shape start(dims.size(), 0);
  start[0] = first;
  Shape extent = dims;
  extent[0] = rows;
  Dataspace file_space = ds.dataspace();
  const auto s = to_hsize(start);
  const auto e = to_hsize(extent);
  ok(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, s.data(), nullptr, e.data(), nullptr), ds.file(),
     "select rows of", object_label("dataset", ds.path()));
  return {std::move(file_space), Dataspace::simple(extent)};
}

}  // namespace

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
  const auto [file_space, mem_space] = row_spaces(*this, dims, first, rows);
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
  const auto [file_space, mem_space] = row_spaces(*this, dims, first, rows);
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

}  // namespace curio::h5
