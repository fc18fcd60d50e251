// Written from the definitions in sparse_conv_ref.h; deliberately loop-for-loop, no blocking.
#include "ref/sparse_conv_ref.h"

#include <algorithm>

namespace esam::ref {

std::vector<double> sparse_conv(const std::vector<float>& in, const std::vector<int32_t>* nbr,
                                const std::vector<float>& w, uint32_t n_out, uint32_t volume, uint32_t cin,
                                uint32_t cout, const std::vector<float>* scale, const std::vector<float>* shift,
                                const std::vector<float>* residual, bool relu) {
  std::vector<double> out(size_t(n_out) * cout, 0.0);
  for (uint32_t o = 0; o < n_out; ++o) {
    double* row = &out[size_t(o) * cout];
    for (uint32_t k = 0; k < volume; ++k) {
      const int64_t src = nbr ? (*nbr)[size_t(o) * volume + k] : int64_t(o);
      if (src < 0) continue;
      for (uint32_t c = 0; c < cin; ++c) {
        const double a = in[size_t(src) * cin + c];
        for (uint32_t n = 0; n < cout; ++n) row[n] += a * double(w[(size_t(k) * cin + c) * cout + n]);
      }
    }
    for (uint32_t n = 0; n < cout; ++n) {
      double v = row[n];
      if (scale) v = v * double((*scale)[n]) + double((*shift)[n]);
      if (residual) v += double((*residual)[size_t(o) * cout + n]);
      if (relu) v = std::max(v, 0.0);
      row[n] = v;
    }
  }
  return out;
}

std::vector<double> dense_conv3d(const std::vector<float>& in, const std::vector<float>& w, uint32_t cin, uint32_t cout,
                                 uint32_t D, uint32_t H, uint32_t W, uint32_t K) {
  const int r = int(K / 2);
  std::vector<double> out(size_t(cout) * D * H * W, 0.0);
  for (uint32_t co = 0; co < cout; ++co)
    for (int d = 0; d < int(D); ++d)
      for (int h = 0; h < int(H); ++h)
        for (int x = 0; x < int(W); ++x) {
          double s = 0;
          for (uint32_t ci = 0; ci < cin; ++ci)
            for (int kd = 0; kd < int(K); ++kd)
              for (int kh = 0; kh < int(K); ++kh)
                for (int kw = 0; kw < int(K); ++kw) {
                  const int sd = d + kd - r, sh = h + kh - r, sw = x + kw - r;
                  if (sd < 0 || sh < 0 || sw < 0 || sd >= int(D) || sh >= int(H) || sw >= int(W)) continue;
                  s += double(in[((size_t(ci) * D + sd) * H + sh) * W + sw]) *
                       double(w[(((size_t(co) * cin + ci) * K + kd) * K + kh) * K + kw]);
                }
          out[((size_t(co) * D + d) * H + h) * W + x] = s;
        }
  return out;
}

}  // namespace esam::ref
