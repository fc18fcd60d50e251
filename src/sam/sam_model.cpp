// SamModel: weights on the device, one encode per image (embedding kept), prompts decoded in batches.
#include "esam/sam/sam_model.h"

#include <chrono>
#include <cmath>
#include <filesystem>

#include "esam/error.h"
#include "model/npy.h"
#include "sam/sam_internal.h"

namespace esam::sam {

using gpu::Tensor;
using Clock = std::chrono::steady_clock;

struct SamModel::Impl {
  explicit Impl(gpu::Context& ctx)
      : rec(ctx),
        act(ctx, "sam activations", gpu::MemoryKind::device, 256ull << 20),
        kept(ctx, "sam embedding", gpu::MemoryKind::device, 8ull << 20) {}
  gpu::Recorder rec;
  gpu::Arena act;                       // one encode's or one decoder batch's activations
  gpu::Arena kept;                      // the image embedding between encode() and decode()
  Tensor embedding;                     // [G·G, D]
  detail::DecoderImageSide image_side;  // the decoder's prompt-independent part, in `kept`
  bool has_embedding = false;
};

SamModel::SamModel(gpu::Context& ctx, model::Weights weights, SamOptions options)
    : ctx_(ctx), weights_(std::move(weights)), options_(std::move(options)) {
  auto arch = weights_.metadata().find("architecture");
  require(arch != weights_.metadata().end(), "SamModel", weights_.source() + ": no \"architecture\" metadata");
  config_ = SamConfig::from_json(arch->second);
  require(options_.decoder_batch >= 1 && options_.decoder_batch <= 256, "SamModel",
          "decoder_batch must be in 1..256, got " + std::to_string(options_.decoder_batch));
  impl_ = std::make_unique<Impl>(ctx_);
}

SamModel::~SamModel() = default;

bool SamModel::has_embedding() const { return impl_->has_embedding; }

const Tensor& SamModel::image_pe() const {
  const int64_t G = config_.embedding_side(), D = config_.decoder.transformer_dim;
  return weights_.device_derived(ctx_, "#sam_dense_pe", {G * G, D},
                                 [&] { return detail::dense_positional_encoding(weights_, config_); });
}

uint64_t SamModel::device_bytes_peak() const {
  return weights_.device_bytes_reserved() + impl_->act.peak_bytes() + impl_->kept.peak_bytes() +
         impl_->rec.scratch_arena().peak_bytes();
}

namespace {

// Writes name.npy into dir after running what was recorded so far.
detail::StageHook make_hook(gpu::Context& ctx, gpu::Recorder& rec, const std::string& dir) {
  if (dir.empty()) return {};
  std::filesystem::create_directories(dir);
  return [&ctx, &rec, dir](const std::string& name, const Tensor& t) {
    rec.run();
    std::vector<float> host(size_t(t.numel()));
    ctx.download(t, host.data(), host.size() * sizeof(float));
    model::write_npy(dir + "/" + name + ".npy", host.data(), std::vector<int64_t>(t.shape.begin(), t.shape.end()));
  };
}

}  // namespace

void SamModel::encode(const std::vector<float>& input_chw) {
  const int64_t S = config_.img_size;
  require(int64_t(input_chw.size()) == 3 * S * S, "SamModel::encode",
          "the preprocessed image must be float32 [3, " + std::to_string(S) + ", " + std::to_string(S) + "], got " +
              std::to_string(input_chw.size()) + " values");
  std::vector<float> hwc(input_chw.size());
  for (int64_t c = 0; c < 3; ++c)
    for (int64_t i = 0; i < S * S; ++i) {
      const float v = input_chw[size_t(c * S * S + i)];
      require(std::isfinite(v), "SamModel::encode", "the preprocessed image holds a non-finite value");
      hwc[size_t(i * 3 + c)] = v;
    }
  auto t0 = Clock::now();
  Impl& m = *impl_;
  m.has_embedding = false;
  m.act.reset();
  m.kept.reset();
  Tensor input = m.act.tensor(gpu::DType::f32, {S, S, 3});
  ctx_.upload(input, hwc.data(), hwc.size() * sizeof(float));
  const detail::StageHook hook = make_hook(ctx_, m.rec, options_.dump_dir);
  detail::Stages st{m.rec, m.act, weights_, config_, &hook};
  Tensor emb = detail::tinyvit_encoder(st, input);
  const int64_t G = config_.embedding_side(), D = config_.neck_dim;
  m.embedding = m.kept.tensor(gpu::DType::f32, {G * G, D});
  m.rec.copy(emb, m.embedding);
  const detail::Stages side{m.rec, m.kept, weights_, config_, nullptr};
  m.image_side = detail::decoder_image_side(side, m.embedding, image_pe());
  m.rec.run();
  m.has_embedding = true;
  times_.encoder_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  times_.decoder_ms = 0;
  times_.decoded_prompts = 0;
  if (!options_.dump_dir.empty()) {
    const auto chw = image_embedding();
    model::write_npy(options_.dump_dir + "/image_embedding.npy", chw.data(), {D, G, G});
  }
}

std::vector<float> SamModel::image_embedding() const {
  require(impl_->has_embedding, "SamModel::image_embedding", "no image has been encoded");
  const int64_t G = config_.embedding_side(), D = config_.neck_dim;
  std::vector<float> hwc(size_t(G * G * D)), chw(hwc.size());
  ctx_.download(impl_->embedding, hwc.data(), hwc.size() * sizeof(float));
  for (int64_t i = 0; i < G * G; ++i)
    for (int64_t d = 0; d < D; ++d) chw[size_t(d * G * G + i)] = hwc[size_t(i * D + d)];
  return chw;
}

DecodeOutputs SamModel::decode(const std::vector<PointPrompt>& prompts) {
  const char* where = "SamModel::decode";
  require(impl_->has_embedding, where, "encode() an image first");
  DecodeOutputs out;
  out.prompts = int(prompts.size());
  out.outputs = config_.mask_tokens();
  out.side = config_.low_res_side();
  if (prompts.empty()) return out;
  const int points = int(prompts[0].labels.size());
  require(points >= 1 && points <= 64, where, "a prompt needs 1..64 points");
  for (const auto& p : prompts)
    require(int(p.labels.size()) == points && p.xy.size() == 2 * p.labels.size(), where,
            "every prompt must have the same number of points, with 2 coordinates each");
  auto t0 = Clock::now();
  Impl& m = *impl_;
  const int M = out.outputs, L = out.side, T = 1 + M + points;
  out.logits.resize(size_t(out.prompts) * M * L * L);
  out.iou.resize(size_t(out.prompts) * M);
  const int64_t G = config_.embedding_side(), D = config_.decoder.transformer_dim;
  const Tensor& pe = image_pe();
  // The largest per-batch tensors ([P·G·G, D] keys, [P, 4G, 4G, D/8] upscaled masks) are bound as storage
  // buffers: a batch is capped so that they fit the device's maxStorageBufferRange.
  const uint64_t per_prompt = uint64_t(std::max<int64_t>(G * G * D, 16 * G * G * (D / 8))) * sizeof(float);
  const uint64_t range = ctx_.caps().max_storage_buffer_range;
  const int batch =
      std::max(1, int(std::min<uint64_t>(uint64_t(options_.decoder_batch), range ? range / per_prompt : 256)));
  std::vector<float> lr, iou;
  for (int first = 0; first < out.prompts; first += batch) {
    const int P = std::min(batch, out.prompts - first);
    std::vector<const float*> xy;
    std::vector<const int*> labels;
    for (int p = first; p < first + P; ++p) {
      xy.push_back(prompts[size_t(p)].xy.data());
      labels.push_back(prompts[size_t(p)].labels.data());
    }
    const std::vector<float> tok = detail::prompt_tokens(weights_, config_, xy, labels, points);
    m.act.reset();
    Tensor tokens = m.act.tensor(gpu::DType::f32, {int64_t(P) * T, D});
    ctx_.upload(tokens, tok.data(), tok.size() * sizeof(float));
    const std::string dump_dir = first == 0 ? options_.dump_dir : std::string();  // dumps: the first batch
    const detail::StageHook hook = make_hook(ctx_, m.rec, dump_dir);
    detail::Stages st{m.rec, m.act, weights_, config_, &hook};
    st.dump("dec_tokens_in", tokens);
    const detail::DecoderBatch b = detail::mask_decoder(st, m.image_side, pe, tokens, uint32_t(P), uint32_t(T));
    m.rec.run();
    lr.resize(size_t(b.low_res.numel()));
    iou.resize(size_t(b.iou.numel()));
    ctx_.download(b.low_res, lr.data(), lr.size() * sizeof(float));
    ctx_.download(b.iou, iou.data(), iou.size() * sizeof(float));
    for (int p = 0; p < P; ++p) {
      for (int k = 0; k < M; ++k) {
        out.iou[size_t(first + p) * M + k] = iou[size_t(p) * M + k];
        float* dst = out.logits.data() + (size_t(first + p) * M + k) * L * L;
        const float* src = lr.data() + size_t(p) * L * L * M + k;
        for (int i = 0; i < L * L; ++i) dst[i] = src[size_t(i) * M];
      }
    }
  }
  times_.decoder_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  times_.decoded_prompts += out.prompts;
  times_.batch = batch;
  return out;
}

double SamModel::encoder_flops() const {
  const SamConfig& c = config_;
  const double S = c.img_size, E0 = c.embed_dims[0];
  double macs = (S / 2) * (S / 2) * (E0 / 2) * 27 + (S / 4) * (S / 4) * E0 * (E0 / 2) * 9;
  double side = S / 4;
  const double h0 = E0 * c.mbconv_expand_ratio;
  macs += c.depths[0] * side * side * (E0 * h0 * 2 + h0 * 9);
  for (int L = 0; L < 4; ++L) {
    const double C = c.embed_dims[size_t(L)];
    if (L > 0) {
      const double w = c.window_sizes[size_t(L)], n = w * w, heads = c.num_heads[size_t(L)];
      const double nwin = std::ceil(side / w) * std::ceil(side / w);
      const double per_block = nwin * n * C * 3 * C + nwin * heads * n * n * (C / heads) * 2 + nwin * n * C * C +
                               side * side * C * 9 + side * side * C * C * c.mlp_ratio * 2;
      macs += c.depths[size_t(L)] * per_block;
    }
    if (L < 3) {
      const double Co = c.embed_dims[size_t(L) + 1], so = std::floor((side - 1) / c.downsample_strides[size_t(L)]) + 1;
      macs += side * side * C * Co + so * so * Co * 9 + so * so * Co * Co;
      side = so;
    }
  }
  macs += side * side * c.embed_dims[3] * c.neck_dim + side * side * c.neck_dim * double(c.neck_dim) * 9;
  return 2 * macs;
}

double SamModel::decoder_flops_per_prompt(int points) const {
  const auto& d = config_.decoder;
  const double D = d.transformer_dim, I = D / d.attention_downsample, G = config_.embedding_side(), GG = G * G;
  const double T = 1 + config_.mask_tokens() + points;
  auto cross = [&](double nq, double nk) { return nq * D * I + 2 * nk * D * I + 2 * nq * nk * I + nq * I * D; };
  double macs = 0;
  for (int l = 0; l < d.depth; ++l)
    macs += 4 * T * D * D + 2 * T * T * D + cross(T, GG) + 2 * T * D * d.mlp_dim + cross(GG, T);
  macs += cross(T, GG);
  macs += GG * D * D + 4 * GG * (D / 4) * (D / 2) + config_.mask_tokens() * (2 * D * D + D * D / 8) +
          16 * GG * (D / 8) * config_.mask_tokens();
  return 2 * macs;
}

}  // namespace esam::sam
