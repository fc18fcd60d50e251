#pragma once
// Naive CPU references for the sparse convolution (double accumulation): the definition over a neighbour
// table, and an independent dense 3-D convolution in PyTorch's conv3d layout for pinning the offset order.
#include <cstdint>
#include <vector>

namespace esam::ref {

// out[o][n] = relu?((Σ_k Σ_c in[nbr[o][k]][c] · W[k][c][n]) · scale[n] + shift[n] + residual[o][n]).
// nbr null = identity (volume 1, neighbour of o is o). Optional vectors may be null.
std::vector<double> sparse_conv(const std::vector<float>& in, const std::vector<int32_t>* nbr,
                                const std::vector<float>& w, uint32_t n_out, uint32_t volume, uint32_t cin,
                                uint32_t cout, const std::vector<float>* scale, const std::vector<float>* shift,
                                const std::vector<float>* residual, bool relu);

// Cross-correlation with zero padding K/2 (odd K), stride 1, like torch.nn.functional.conv3d:
// in [Cin][D][H][W], w [Cout][Cin][K][K][K] -> out [Cout][D][H][W].
std::vector<double> dense_conv3d(const std::vector<float>& in, const std::vector<float>& w, uint32_t cin, uint32_t cout,
                                 uint32_t D, uint32_t H, uint32_t W, uint32_t K);

}  // namespace esam::ref
