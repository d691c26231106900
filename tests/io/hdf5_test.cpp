// io/hdf5: round trips of every dtype and shape, chunked/compressed and extendible datasets,
// shape/dtype mismatch messages, bad and missing files, attributes and root stamps.
#include <doctest/doctest.h>

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "support/io_support.hpp"
#include "engine/error.hpp"
#include "io/files/hdf5.hpp"

using namespace curio;
using curio::test::contains;
using curio::test::error_of;

using curio::test::TempDir;

namespace {

template <class T>
std::vector<T> ramp(std::size_t count) {
  std::vector<T> values(count);
  for (std::size_t i = 0; i < count; ++i) values[i] = static_cast<T>((i * 7 + 3) % 251);
  return values;
}

}  // namespace

TEST_CASE_TEMPLATE("hdf5: 1-D and 2-D arrays round trip", T, float, double, std::int32_t, std::int64_t, std::uint8_t) {
  const TempDir tmp;
  const std::string path = tmp.file("arrays.h5");
  const std::vector<T> vector = ramp<T>(5);
  const std::vector<T> matrix = ramp<T>(3 * 4);  // (3 x 4) row-major
  {
    h5::File file = h5::File::create(path);
    file.write<T>("v", vector, {5});
    file.write<T>("group/m", matrix, {3, 4});
    file.write<T>("empty", std::vector<T>{}, {0, 4});
    file.write<T>("scalar", std::vector<T>{T(9)}, {});
  }
  const h5::File file = h5::File::open_read(path);
  CHECK(file.read<T>("v", {5}) == vector);
  CHECK(file.read<T>("group/m", {3, 4}) == matrix);
  CHECK(file.read<T>("/group/m") == matrix);
  CHECK(file.read<T>("empty", {0, 4}).empty());
  CHECK(file.read<T>("scalar", {}) == std::vector<T>{T(9)});
  const h5::Dataset ds = file.open_dataset("group/m");
  CHECK(ds.dtype() == h5::dtype_of<T>());
  CHECK(ds.shape() == h5::Shape{3, 4});
  CHECK(ds.path() == "/group/m");
  // rows 1..2 of the matrix
  CHECK(ds.read_rows<T>(1, 2) == std::vector<T>(matrix.begin() + 4, matrix.end()));
  // a group handle addresses relative paths
  const h5::Group group = file.open_group("group");
  CHECK(group.read<T>("m", {3, 4}) == matrix);
}

TEST_CASE("hdf5: shape, rank and dtype are checked before reading") {
  const TempDir tmp;
  const std::string path = tmp.file("ckpt.h5");
  {
    h5::File file = h5::File::create(path);
    file.write<float>("algo/actor/W0", std::vector<float>(17 * 256, 1.0f), {17, 256});
  }
  const h5::File file = h5::File::open_read(path);
  CHECK(error_of([&] { (void)file.read<float>("algo/actor/W0", {11, 256}); }) ==
        "file " + path + ": dataset /algo/actor/W0 has shape 17x256, expected 11x256");
  CHECK(contains(error_of([&] { (void)file.read<float>("algo/actor/W0", {17}); }), "has shape 17x256, expected 17"));
  CHECK(error_of([&] { (void)file.read<double>("algo/actor/W0"); }) ==
        "file " + path + ": dataset /algo/actor/W0 has dtype float32, expected float64");
  CHECK(file.read<float>("algo/actor/W0", {h5::kAnyDim, 256}).size() == 17 * 256);
  CHECK(contains(error_of([&] { (void)file.read<float>("algo/actor/W1"); }), "file " + path + ": dataset /algo/actor/W1 is missing"));
  CHECK(contains(error_of([&] { (void)file.open_group("nope/deeper"); }), "group /nope/deeper is missing"));
  CHECK(file.exists("algo/actor/W0"));
  CHECK(file.is_dataset("algo/actor/W0"));
  CHECK(file.is_group("algo/actor"));
  CHECK_FALSE(file.is_group("algo/actor/W0"));
  CHECK_FALSE(file.exists("algo/critic/W0"));
}

TEST_CASE("hdf5: writes are checked against the dataset's shape") {
  const TempDir tmp;
  const std::string path = tmp.file("w.h5");
  h5::File file = h5::File::create(path);
  CHECK(contains(error_of([&] { file.write<float>("x", std::vector<float>(5), {2, 3}); }), "has shape 2x3 (6 values); got 5 values"));
  h5::Dataset ds = file.create_dataset("y", h5::Dtype::kFloat64, {2, 3});
  CHECK(contains(error_of([&] { ds.write_rows<double>(1, std::vector<double>(6)); }), "cannot write 6 values at row 1"));
  CHECK(contains(error_of([&] { ds.write_rows<double>(0, std::vector<double>(4)); }), "cannot write 4 values"));
  CHECK(contains(error_of([&] { file.create_dataset("y", h5::Dtype::kFloat64, {2}); }), "create dataset /y failed"));
  CHECK(contains(error_of([&] { file.create_dataset("z", h5::Dtype::kFloat64, {2, 2, 2}); }), "rank 3 is not supported"));
}

TEST_CASE("hdf5: chunked, shuffled, gzip-compressed and extendible datasets") {
  const TempDir tmp;
  const std::string path = tmp.file("big.h5");
  const std::size_t rows = 10000, cols = 17;
  std::vector<float> data(rows * cols);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<float>(i % 97) * 0.25f;
  {
    h5::File file = h5::File::create(path);
    file.write<float>("observations", data, {rows, cols}, h5::WriteOptions::compressed(1));
    h5::WriteOptions checked = h5::WriteOptions::compressed(4);
    checked.fletcher32 = true;
    file.write<float>("checked", data, {rows, cols}, checked);
    // extendible: grow by appending rows
    h5::WriteOptions grow;
    grow.extendible = true;
    grow.chunk_rows = 64;
    h5::Dataset ds = file.create_dataset("grow", h5::Dtype::kInt32, {0, 3}, grow);
    for (int r = 0; r < 100; ++r) {
      const std::vector<std::int32_t> row{r, r + 1, r + 2};
      ds.append_rows<std::int32_t>(row);
    }
    CHECK(ds.shape() == h5::Shape{100, 3});
    ds.resize_rows(40);
    // a small fixed dataset still accepts the compressed option (chunk capped at its rows)
    file.write<double>("small", std::vector<double>{1, 2, 3}, {3}, h5::WriteOptions::compressed());
  }
  // the repetitive data compresses well below its raw size
  CHECK(std::filesystem::file_size(path) < 2 * rows * cols * sizeof(float));
  const h5::File file = h5::File::open_read(path);
  CHECK(file.read<float>("observations", {rows, cols}) == data);
  CHECK(file.read<float>("checked", {rows, cols}) == data);
  const std::vector<std::int32_t> grown = file.read<std::int32_t>("grow", {40, 3});
  CHECK(grown[39 * 3 + 2] == 41);
  CHECK(file.read<double>("small") == std::vector<double>{1, 2, 3});
}

TEST_CASE("hdf5: a missing file, a directory, random bytes and a truncated file are errors naming the file") {
  const TempDir tmp;
  const std::string missing = tmp.file("missing.h5");
  CHECK(error_of([&] { (void)h5::File::open_read(missing); }) == "file " + missing + ": does not exist");
  CHECK(contains(error_of([&] { (void)h5::File::open_rw(tmp.dir.string()); }), "is a directory"));

  // random bytes
  const std::string noise = tmp.file("noise.h5");
  {
    std::mt19937 rng(7);
    std::ofstream out(noise, std::ios::binary);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>(rng() & 0xff));
  }
  CHECK(error_of([&] { (void)h5::File::open_read(noise); }) == "file " + noise + ": is not an HDF5 file (no HDF5 signature found)");
  CHECK(contains(error_of([&] { (void)h5::File::open_rw(noise); }), noise));

  // a real file cut in half
  const std::string cut = tmp.file("cut.h5");
  {
    h5::File file = h5::File::create(cut);
    file.write<double>("x", std::vector<double>(4096, 1.0), {4096});
  }
  std::filesystem::resize_file(cut, std::filesystem::file_size(cut) / 2);
  const std::string truncated = error_of([&] {
    const h5::File file = h5::File::open_read(cut);
    (void)file.read<double>("x");
  });
  CHECK(contains(truncated, "file " + cut));
  CHECK(contains(truncated, "truncated file"));

  // creating in a directory that does not exist
  const std::string nowhere = tmp.file("no/such/dir/x.h5");
  CHECK(contains(error_of([&] { (void)h5::File::create(nowhere); }), "file " + nowhere + ": create failed"));
}

TEST_CASE("hdf5: attributes round trip on files, groups and datasets") {
  const TempDir tmp;
  const std::string path = tmp.file("attrs.h5");
  {
    h5::File file = h5::File::create(path);
    file.write_string_attr("note", "first");
    file.write_string_attr("note", "ünïcode α → β");  // overwrite
    file.write_string_list_attr("names", {"eval/return_mean", "train/alpha", ""});
    file.write_string_list_attr("none", {});
    file.write_int_attr("count", -42);
    file.write_real_attr("rate", 0.1);
    h5::Group group = file.create_group("net/actor");
    group.write_string_attr("activation", "relu");
    h5::Dataset ds = group.write<float>("W0", std::vector<float>{1, 2}, {2});
    ds.write_int_attr("in_features", 2);
  }
  const h5::File file = h5::File::open_read(path);
  CHECK(file.read_string_attr("note") == "ünïcode α → β");
  CHECK(file.read_string_list_attr("names") == std::vector<std::string>{"eval/return_mean", "train/alpha", ""});
  CHECK(file.read_string_list_attr("none").empty());
  CHECK(file.read_int_attr("count") == -42);
  CHECK(file.read_real_attr("rate") == 0.1);
  CHECK(file.read_real_attr("count") == -42.0);  // integers read as reals
  CHECK(file.open_group("net/actor").read_string_attr("activation") == "relu");
  CHECK(file.open_dataset("net/actor/W0").read_int_attr("in_features") == 2);
  CHECK(file.has_attr("note"));
  CHECK_FALSE(file.has_attr("nope"));
  CHECK(contains(error_of([&] { (void)file.read_string_attr("nope"); }), "file " + path + ": / has no attribute 'nope'"));
  CHECK(contains(error_of([&] { (void)file.read_int_attr("note"); }), "attribute /@note is not an integer"));
  CHECK(contains(error_of([&] { (void)file.read_string_attr("count"); }), "is not a string"));
  CHECK(contains(error_of([&] { (void)file.read_string_attr("names"); }), "has 3 elements, expected a scalar"));
}

TEST_CASE("hdf5: root stamp and format checks") {
  const TempDir tmp;
  const std::string path = tmp.file("stamp.h5");
  {
    h5::File file = h5::File::create(path);
    h5::RootStamp stamp;
    stamp.format = "curio.test";
    stamp.schema_version = 2;
    stamp.mujoco_version = "2.2.2";
    stamp.config = "[train]\nbatch_size = 256\n";
    h5::stamp_root(file, stamp);
  }
  const h5::File file = h5::File::open_read(path);
  const h5::RootStamp stamp = h5::read_root_stamp(file);
  CHECK(stamp.format == "curio.test");
  CHECK(stamp.schema_version == 2);
  CHECK(stamp.curio_version == std::string(h5::curio_version()));
  CHECK(!stamp.curio_version.empty());
  CHECK(stamp.mujoco_version == "2.2.2");
  CHECK(stamp.created_utc.size() == 20);  // 2024-05-01T12:00:00Z
  CHECK(stamp.created_utc.back() == 'Z');
  CHECK(stamp.config == "[train]\nbatch_size = 256\n");
  h5::expect_format(file, "curio.test", 2);
  CHECK(error_of([&] { h5::expect_format(file, "curio.checkpoint", 2); }) ==
        "file " + path + ": format is 'curio.test', expected 'curio.checkpoint'");
  CHECK(contains(error_of([&] { h5::expect_format(file, "curio.test", 1); }), "schema_version 2 is not supported by this build (1..1)"));

  // a plain HDF5 file without the stamp
  const std::string plain = tmp.file("plain.h5");
  { h5::File other = h5::File::create(plain); }
  const h5::File other = h5::File::open_read(plain);
  CHECK(contains(error_of([&] { (void)h5::read_root_stamp(other); }), "root attribute 'format' is missing (not a curio file?)"));
  CHECK(contains(error_of([&] { h5::expect_format(other, "curio.test", 1); }), "not a curio file"));
}

TEST_CASE("hdf5: handles move and close once; a read-only file refuses writes with the file name") {
  const TempDir tmp;
  const std::string path = tmp.file("move.h5");
  h5::File a = h5::File::create(path);
  h5::File b = std::move(a);
  CHECK_FALSE(a.valid());
  CHECK(b.valid());
  b.write<double>("x", std::vector<double>{1.0}, {1});
  b.flush();
  b.close();
  CHECK_FALSE(b.valid());
  b.close();  // a second close is a no-op
  h5::File ro = h5::File::open_read(path);
  CHECK(contains(error_of([&] { ro.write<double>("y", std::vector<double>{1.0}, {1}); }), "file " + path + ": create dataset /y failed"));
  ro.close();
  h5::File rw = h5::File::open_rw(path, h5::FileOptions{false});
  CHECK(rw.read<double>("x") == std::vector<double>{1.0});
}
