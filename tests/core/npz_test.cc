// .npz/.npy files: CRC-32 against its published check value, round trips, and NumPy itself
// (Debian's python3-numpy) reading ours and writing the files we read.
#include "evtraj/core/util/npz.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj {
namespace {

namespace fs = std::filesystem;

// A python3 that imports numpy, or "" (the NumPy checks are then skipped).
std::string NumpyPython() {
  for (const char* p : {"/usr/bin/python3", "python3"}) {
    const std::string cmd = std::string(p) + " -c 'import numpy' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return p;
  }
  return "";
}

fs::path TempDir() {
  const fs::path d = fs::temp_directory_path() / ("evtraj_npz_test_" + std::to_string(getpid()));
  fs::create_directories(d);
  return d;
}

NpzMembers Sample() {
  std::vector<double> f(2 * 3 * 3);
  for (size_t i = 0; i < f.size(); ++i) f[i] = 0.1 * static_cast<double>(i) - 1.0 / 3.0;
  return {{"inputs", NpyArray::Float64({2, 3, 3}, f)},
          {"window_id", NpyArray::Int64({2}, {7, -9000000000})},
          {"throw", NpyArray::Int32({2}, {3, 4})},
          {"window_type", NpyArray::Uint8({2}, {0, 2})},
          {"units", NpyArray::String("px,px,ms")},
          {"empty", NpyArray::Float64({0, 45, 3}, {})}};
}

TEST(Npz, Crc32MatchesTheStandardCheckValue) {
  // the CRC-32/ISO-HDLC check value of "123456789" (zip, zlib, PNG)
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(Crc32(""), 0u);
  EXPECT_EQ(Crc32("56789", Crc32("1234")), 0xCBF43926u);
}

TEST(Npz, RoundTripsEveryDtypeAndIsDeterministic) {
  const NpzMembers in = Sample();
  const std::string bytes = EncodeNpz(in);
  EXPECT_EQ(bytes, EncodeNpz(in));
  const NpzMembers out = DecodeNpz(bytes, "sample.npz");
  ASSERT_EQ(out.size(), in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].first, in[i].first);
    EXPECT_EQ(out[i].second.dtype, in[i].second.dtype);
    EXPECT_EQ(out[i].second.shape, in[i].second.shape);
    EXPECT_EQ(out[i].second.data, in[i].second.data);
  }
  EXPECT_EQ(NpzMember(out, "units", "s").ToText("units"), "px,px,ms");
  EXPECT_EQ(NpzMember(out, "window_id", "s").ToInt64s("id"),
            (std::vector<int64_t>{7, -9000000000}));
  EXPECT_DOUBLE_EQ(NpzMember(out, "inputs", "s").ToDoubles("in")[4], 0.4 - 1.0 / 3.0);
  // NumPy's header alignment: data starts at a multiple of 64 bytes
  const std::string npy = EncodeNpy(in[0].second);
  EXPECT_EQ((npy.size() - in[0].second.data.size()) % 64, 0u);
}

TEST(Npz, CorruptOrForeignFilesGiveClearErrors) {
  const std::string bytes = EncodeNpz(Sample());
  auto error_of = [](const std::string& b) {
    try {
      DecodeNpz(b, "x.npz");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of("hello, not a zip file at all").find("no end-of-central-directory"),
            std::string::npos);
  EXPECT_NE(error_of(bytes.substr(0, 10)).find("too short"), std::string::npos);
  // the central directory survives, the first member's data is cut away
  std::string cut = bytes.substr(bytes.size() - 400);
  EXPECT_NE(error_of(cut).find("truncated zip archive"), std::string::npos) << error_of(cut);
  std::string flipped = bytes;
  flipped[200] ^= 0x01;  // a data byte of the first member
  EXPECT_NE(error_of(flipped).find("CRC-32 mismatch"), std::string::npos) << error_of(flipped);

  std::string fortran = EncodeNpy(NpyArray::Float64({2}, {1, 2}));
  fortran.replace(fortran.find("False"), 5, "True ");
  EXPECT_THROW(
      {
        try {
          DecodeNpy(fortran, "f.npy");
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("fortran_order"), std::string::npos);
          throw;
        }
      },
      Error);
  std::string big_endian = EncodeNpy(NpyArray::Float64({2}, {1, 2}));
  big_endian.replace(big_endian.find("<f8"), 3, ">f8");
  EXPECT_THROW(DecodeNpy(big_endian, "b.npy"), Error);
}

TEST(Npz, NumpyLoadsWhatWeWrite) {
  const std::string py = NumpyPython();
  if (py.empty()) GTEST_SKIP() << "python3-numpy not installed: apt-get install python3-numpy";
  const fs::path dir = TempDir();
  WriteNpz(dir / "ours.npz", Sample());
  const std::string script = R"(
import sys, numpy as np
d = np.load(sys.argv[1])
assert d["inputs"].shape == (2, 3, 3) and d["inputs"].dtype == np.float64
assert abs(d["inputs"][0, 1, 1] - (0.4 - 1/3)) < 1e-15
assert d["window_id"].tolist() == [7, -9000000000] and d["window_id"].dtype == np.int64
assert d["throw"].dtype == np.int32 and d["throw"].tolist() == [3, 4]
assert d["window_type"].dtype == np.uint8 and d["window_type"].tolist() == [0, 2]
assert str(d["units"]) == "px,px,ms"
assert d["empty"].shape == (0, 45, 3)
print("ok")
)";
  WriteFileAtomic(dir / "check.py", script);
  const std::string cmd = py + " " + (dir / "check.py").string() + " " +
                          (dir / "ours.npz").string() + " > " + (dir / "out.txt").string() +
                          " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << ReadFile(dir / "out.txt");
  fs::remove_all(dir);
}

TEST(Npz, WeReadWhatNumpyWrites) {
  const std::string py = NumpyPython();
  if (py.empty()) GTEST_SKIP() << "python3-numpy not installed: apt-get install python3-numpy";
  const fs::path dir = TempDir();
  const std::string script = R"(
import sys, numpy as np
p = np.arange(2 * 45 * 3, dtype=np.float64).reshape(2, 45, 3) * 0.25
np.savez(sys.argv[1] + "/numpy.npz", window_id=np.array([5, 6]), predictions=p,
         units=np.array("px,px,ms"), f32=np.array([1.5, -2.0], dtype=np.float32))
np.savez_compressed(sys.argv[1] + "/compressed.npz", predictions=p)
)";
  WriteFileAtomic(dir / "write.py", script);
  const std::string cmd = py + " " + (dir / "write.py").string() + " " + dir.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const NpzMembers m = ReadNpz(dir / "numpy.npz");
  EXPECT_EQ(NpzMember(m, "window_id", "n").ToInt64s("id"), (std::vector<int64_t>{5, 6}));
  const NpyArray& p = NpzMember(m, "predictions", "n");
  EXPECT_EQ(p.shape, (std::vector<int64_t>{2, 45, 3}));
  const std::vector<double> v = p.ToDoubles("p");
  for (size_t i = 0; i < v.size(); ++i) ASSERT_EQ(v[i], 0.25 * static_cast<double>(i));
  EXPECT_EQ(NpzMember(m, "units", "n").ToText("units"), "px,px,ms");
  EXPECT_EQ(NpzMember(m, "f32", "n").ToDoubles("f32"), (std::vector<double>{1.5, -2.0}));
  try {
    ReadNpz(dir / "compressed.npz");
    ADD_FAILURE() << "a deflated member was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("numpy.savez, not numpy.savez_compressed"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace evtraj
