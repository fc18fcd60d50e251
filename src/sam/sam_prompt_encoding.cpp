// SAM's prompt encoder for point prompts, on the host (a few hundred floats per prompt): random-Fourier
// positional encoding of the points plus the learned label embeddings, and the dense encoding of the grid.
#include <cmath>

#include "esam/error.h"
#include "sam/sam_internal.h"

namespace esam::sam::detail {

namespace {

// pe(u, v) for u, v in [0, 1]: [sin(2π·(2c − 1)·G), cos(...)] with G the fixed Gaussian matrix [2, D/2].
void fourier(const model::HostTensor& g, float u, float v, float* out, int half) {
  const float two_pi = 6.283185307179586f;
  for (int j = 0; j < half; ++j) {
    const float t = two_pi * ((2.f * u - 1.f) * g.data[size_t(j)] + (2.f * v - 1.f) * g.data[size_t(half + j)]);
    out[j] = std::sin(t);
    out[half + j] = std::cos(t);
  }
}

}  // namespace

std::vector<float> prompt_tokens(const model::Weights& w, const SamConfig& cfg, const std::vector<const float*>& xy,
                                 const std::vector<const int*>& labels, int points) {
  const int D = cfg.decoder.transformer_dim, half = D / 2, M = cfg.mask_tokens();
  const int T = 1 + M + points;
  const auto& g = w.host("prompt_encoder.pe_layer.positional_encoding_gaussian_matrix");
  const auto& iou_token = w.host("mask_decoder.iou_token.weight");
  const auto& mask_tokens = w.host("mask_decoder.mask_tokens.weight");
  const auto& not_a_point = w.host("prompt_encoder.not_a_point_embed.weight");
  const model::HostTensor* point_embed[4];
  for (int i = 0; i < 4; ++i)
    point_embed[i] = &w.host("prompt_encoder.point_embeddings." + std::to_string(i) + ".weight");
  std::vector<float> out(xy.size() * size_t(T) * size_t(D));
  for (size_t p = 0; p < xy.size(); ++p) {
    float* row = out.data() + p * size_t(T) * size_t(D);
    std::copy(iou_token.data.begin(), iou_token.data.end(), row);
    std::copy(mask_tokens.data.begin(), mask_tokens.data.end(), row + D);
    for (int k = 0; k < points; ++k) {
      float* e = row + size_t(1 + M + k) * size_t(D);
      const int label = labels[p][k];
      require(label >= -1 && label <= 3, "SAM prompt", "point label " + std::to_string(label) + " is not in -1..3");
      if (label == -1) {
        std::copy(not_a_point.data.begin(), not_a_point.data.end(), e);  // the padding point: no position
        continue;
      }
      const float x = xy[p][2 * k], y = xy[p][2 * k + 1];
      require(std::isfinite(x) && std::isfinite(y), "SAM prompt", "a point coordinate is not finite");
      fourier(g, (x + 0.5f) / float(cfg.img_size), (y + 0.5f) / float(cfg.img_size), e, half);
      const auto& le = *point_embed[label];
      for (int d = 0; d < D; ++d) e[d] += le.data[size_t(d)];
    }
  }
  return out;
}

std::vector<float> dense_positional_encoding(const model::Weights& w, const SamConfig& cfg) {
  const int D = cfg.decoder.transformer_dim, G = cfg.embedding_side();
  const auto& g = w.host("prompt_encoder.pe_layer.positional_encoding_gaussian_matrix");
  std::vector<float> pe(size_t(G) * size_t(G) * size_t(D));
  for (int y = 0; y < G; ++y)
    for (int x = 0; x < G; ++x)
      fourier(g, (float(x) + 0.5f) / float(G), (float(y) + 0.5f) / float(G), pe.data() + (size_t(y) * G + x) * D,
              D / 2);
  return pe;
}

}  // namespace esam::sam::detail
