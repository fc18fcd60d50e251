// Weights files: safetensors parsing and its failure modes, the official layout and its validation,
// the config JSON, and .npy round trips.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "model/layout.h"
#include "model/npy.h"
#include "esam/model/weights.h"
#include "harness.h"
#include "kernel_expect.h"

namespace fs = std::filesystem;
using namespace esam::model;

namespace {

ModelConfig tiny_config() {
  ModelConfig c;
  c.variant = "tiny";
  c.init_dim = 8;
  c.planes = {8, 16, 16, 32, 32, 16, 16, 16};
  c.layers = {1, 1, 1, 1, 1, 1, 1, 1};
  c.d_model = 32;
  c.num_heads = 4;
  c.ffn_dim = 64;
  c.merge_hidden = 64;
  c.merge_dim = 32;
  c.num_sem_classes = 20;
  return c;
}

std::map<std::string, HostTensor> random_tensors(const ModelConfig& c, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  std::map<std::string, HostTensor> out;
  for (auto& [k, shape] : expected_layout(c)) {
    HostTensor t;
    t.shape = shape;
    t.data.resize(size_t(t.numel()));
    for (auto& v : t.data) v = k.find("num_batches_tracked") != std::string::npos ? 7.f : u(rng);
    out[k] = t;
  }
  return out;
}

std::string temp_path(const std::string& name) {
  auto dir = fs::temp_directory_path() / "esam_test_weights";
  fs::create_directories(dir);
  return (dir / name).string();
}

std::vector<uint8_t> read_all(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void write_all(const std::string& p, const std::vector<uint8_t>& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
// Replaces the JSON header of a safetensors file (keeps the data section).
void rewrite_header(const std::string& src, const std::string& dst, const std::function<void(std::string&)>& edit) {
  auto b = read_all(src);
  uint64_t hlen;
  std::memcpy(&hlen, b.data(), 8);
  std::string h(b.begin() + 8, b.begin() + 8 + long(hlen));
  edit(h);
  uint64_t n = h.size();
  std::vector<uint8_t> out(8);
  std::memcpy(out.data(), &n, 8);
  out.insert(out.end(), h.begin(), h.end());
  out.insert(out.end(), b.begin() + 8 + long(hlen), b.end());
  write_all(dst, out);
}

}  // namespace

TEST(ModelWeights, OfficialEsamELayoutHas547TensorsAnd46_8MParameters) {
  TensorLayout l = expected_layout(ModelConfig{});
  EXPECT_EQ(l.size(), 547u);
  int64_t params = 0;
  for (auto& [k, s] : l) {
    if (k.find("running_") != std::string::npos || k.find("num_batches_tracked") != std::string::npos) continue;
    int64_t n = 1;
    for (auto d : s) n *= d;
    params += n;
  }
  EXPECT_NEAR(double(params), 46.76e6, 0.1e6);
  EXPECT_EQ(l.at("backbone.conv0p1s1.kernel"), (std::vector<int64_t>{125, 3, 32}));
  EXPECT_EQ(l.at("backbone.block5.0.conv1.kernel"), (std::vector<int64_t>{27, 384, 256}));
  EXPECT_EQ(l.at("backbone.block8.0.downsample.0.kernel"), (std::vector<int64_t>{128, 96}));
  EXPECT_EQ(l.at("memory.conv_convert.3.0.kernel"), (std::vector<int64_t>{768, 256}));
  EXPECT_EQ(l.at("decoder.x_pts_mask.0.weight"), (std::vector<int64_t>{256, 99}));
  EXPECT_EQ(l.at("pool.pts_proj2.3.weight"), (std::vector<int64_t>{1, 96}));
  EXPECT_FALSE(l.count("pool.pts_proj2.3.bias"));
  ModelConfig esam;
  esam.merge_norm = MergeNorm::batch;
  EXPECT_TRUE(expected_layout(esam).count("merge_head.net.1.running_mean"));
}

TEST(ModelWeights, SaveLoadRoundTripIsExact) {
  ModelConfig c = tiny_config();
  auto tensors = random_tensors(c, 1);
  Weights w = Weights::from_tensors(c, tensors);
  std::string p = temp_path("tiny.safetensors");
  w.save(p, {{"note", "test"}});
  Weights r = Weights::load(p);
  EXPECT_EQ(r.metadata().at("note"), "test");
  EXPECT_EQ(r.config().to_json(), c.to_json());
  ASSERT_EQ(r.tensors().size(), tensors.size());
  for (auto& [k, t] : tensors) {
    EXPECT_EQ(r.host(k).shape, t.shape) << k;
    EXPECT_EQ(r.host(k).data, t.data) << k;
  }
  validate_layout(r);
}

// Uploaded weights live in an arena owned by the weights: loading a model again on the same device gives the
// memory of the previous one back instead of accumulating it.
TEST(ModelWeights, DeviceCopiesAreReleasedWithTheWeights) {
  auto& ctx = esam::test::ctx();
  const uint64_t before = ctx.device_bytes_allocated();
  for (int round = 0; round < 3; ++round) {
    Weights w = Weights::from_tensors(tiny_config(), random_tensors(tiny_config(), 3));
    const auto& t = w.device(ctx, "decoder.out_norm.weight");
    EXPECT_GT(t.numel(), 0);
    EXPECT_GT(w.device_bytes_reserved(), 0u);
    EXPECT_GT(ctx.device_bytes_allocated(), before);
  }
  EXPECT_EQ(ctx.device_bytes_allocated(), before);
}

TEST(ModelWeights, ValidationListsEveryBadKey) {
  ModelConfig c = tiny_config();
  auto tensors = random_tensors(c, 2);
  tensors.erase("decoder.out_norm.weight");
  tensors.erase("backbone.bn0.bn.running_var");
  tensors["decoder.query"] = HostTensor{{2}, {1, 2}};
  tensors["decoder.x_mask.0.weight"].shape = {16, 32};  // transposed
  std::string msg = esam::test::error_of([&] { validate_layout(Weights::from_tensors(c, tensors)); });
  EXPECT_NE(msg.find("2 missing keys"), std::string::npos) << msg;
  EXPECT_NE(msg.find("decoder.out_norm.weight"), std::string::npos) << msg;
  EXPECT_NE(msg.find("backbone.bn0.bn.running_var"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1 unexpected keys:\n    decoder.query"), std::string::npos) << msg;
  EXPECT_NE(msg.find("decoder.x_mask.0.weight is [16, 32], expected [32, 16]"), std::string::npos) << msg;
}

TEST(ModelWeights, CorruptFilesAreClearErrors) {
  ModelConfig c = tiny_config();
  std::string good = temp_path("good.safetensors");
  Weights::from_tensors(c, random_tensors(c, 3)).save(good);
  auto bytes = read_all(good);
  std::string p = temp_path("bad.safetensors");

  esam::test::expect_error([&] { Weights::load(temp_path("absent.safetensors")); }, "weights file not found");
  write_all(p, {1, 2, 3});
  esam::test::expect_error([&] { Weights::load(p); }, "shorter than its 8-byte header");
  write_all(p, std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(bytes.size() / 2)));
  esam::test::expect_error([&] { Weights::load(p); }, "outside the");
  auto huge = bytes;
  huge[7] = 0x7f;
  write_all(p, huge);
  esam::test::expect_error([&] { Weights::load(p); }, "exceeds the file size");
  rewrite_header(good, p, [](std::string& h) { h[0] = '['; });
  esam::test::expect_error([&] { Weights::load(p); }, "not JSON");
  rewrite_header(good, p, [](std::string& h) {
    auto i = h.find("\"F32\"");
    h.replace(i, 5, "\"Q99\"");
  });
  esam::test::expect_error([&] { Weights::load(p); }, "unsupported dtype Q99");
  rewrite_header(good, p, [](std::string& h) {
    auto i = h.find("\"esam-vk-weights\"");
    h.replace(i, 17, "\"something-else!\"");
  });
  esam::test::expect_error([&] { Weights::load(p); }, "convert official checkpoints");
  rewrite_header(good, p, [](std::string& h) {
    auto i = h.find("\\\"d_model\\\"");
    h.insert(i, "\\\"bogus_key\\\":1,");
  });
  esam::test::expect_error([&] { Weights::load(p); }, "unknown config keys: bogus_key");
  // A NaN in the data section.
  auto nan = bytes;
  uint64_t hlen;
  std::memcpy(&hlen, nan.data(), 8);
  float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan.data() + 8 + hlen + 16, &q, 4);
  write_all(p, nan);
  esam::test::expect_error([&] { Weights::load(p); }, "NaN");
}

TEST(ModelWeights, NpyRoundTripAndErrors) {
  std::string p = temp_path("a.npy");
  std::vector<float> f = {1.5f, -2.f, 3.25f, 0.f, 7.f, -1e-8f};
  write_npy(p, f.data(), {2, 3});
  NpyArray a = read_npy(p);
  EXPECT_EQ(a.dtype, "f4");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(a.as_f32(), f);
  std::vector<int32_t> i = {-5, 4, 3};
  write_npy(p, i.data(), {3});
  EXPECT_EQ(read_npy(p).as_i32(), i);
  EXPECT_EQ(read_npy(p).shape, (std::vector<int64_t>{3}));
  auto b = read_all(p);
  b.pop_back();
  write_all(p, b);
  esam::test::expect_error([&] { read_npy(p); }, "the header says 12");
  write_all(p, {'x', 'y'});
  esam::test::expect_error([&] { read_npy(p); }, "not a .npy file");
}

// A forged .npy header whose shape overflows (or exceeds the data) is an error naming the problem, not a
// wrapped size: found by fuzz_npy.
TEST(ModelWeights, NpyShapeBeyondTheDataIsAnError) {
  auto write = [](const std::string& path, const std::string& shape, size_t data_bytes) {
    std::string h = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + shape + "), }";
    h.append((64 - (10 + h.size() + 1) % 64) % 64, ' ');
    h += '\n';
    std::ofstream f(path, std::ios::binary);
    const uint16_t len = uint16_t(h.size());
    f.write("\x93NUMPY\x01\x00", 8);
    f.write(reinterpret_cast<const char*>(&len), 2);
    f << h << std::string(data_bytes, '\0');
  };
  const std::string p = temp_path("forged.npy");
  write(p, "5567324075807735808, 3", 12);
  EXPECT_NE(esam::test::error_of([&] { read_npy(p); }).find("is too large"), std::string::npos);
  write(p, "99999999999999999999", 4);
  EXPECT_NE(esam::test::error_of([&] { read_npy(p); }).find("too large"), std::string::npos);
  write(p, "0, 7", 0);
  EXPECT_EQ(read_npy(p).numel(), 0);
  write(p, "3", 12);
  EXPECT_EQ(read_npy(p).numel(), 3);
}
