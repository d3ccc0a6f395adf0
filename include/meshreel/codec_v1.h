// MeshReel's .3ba version 1: the thesis trajectory PCA, then
//  - the basis quantised per column (step chosen so its error stays a tenth of the coefficients'), coded
//    with linear prediction in time (basis columns are smooth trajectories);
//  - the control trajectories C re-fitted to the quantised basis, quantised with one step for all components
//    (the MSE-optimal choice under an orthonormal transform), predicted from already-coded mesh neighbours
//    (neighbouring vertices have similar coefficients) in breadth-first order;
//  - both entropy-coded with an adaptive binary range coder (contexts per component and neighbour activity);
//  - triangles with meshoptimizer's index codec, then zstd; UVs quantised to uv_bits and range-coded with the
//    per-corner UV indices (predicted from the triangle's earlier corners); optional embedded texture
//    (PNG/JPEG bytes).
// Container: magic, version, sections each with tag, sizes and CRC-32. docs/formats.md has the layout.
#pragma once

#include <string>
#include <vector>

#include "meshreel/compressed_animation.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"

namespace meshreel {

struct CodecV1Params {
  int components = 0;                // n; 0: chosen with the quantisation to meet a bound
  double max_error_mm = 0.0;         // largest vertex error over all frames, after quantisation
  double kg_percent = 0.0;           // KG error bound, after quantisation
  double coefficient_step_mm = 0.0;  // 0: automatic (meets the bound; with `components` alone, adds at most
                                     // ~10% to the truncation error)
  int uv_bits = 16;                  // UV quantisation (1/65535 of the texture by default)
  bool embed_texture = true;         // store the topology's texture bytes (or its texture_path file)
  int zstd_level = 19;
};

struct CodecV1Sizes {
  uint64_t header = 0, mean = 0, basis = 0, coefficients = 0, topology = 0, uvs = 0, texture = 0, total = 0;
};

struct CodecV1Result {
  std::string bytes;               // the whole file
  CompressedAnimation decoded;     // exactly what read_3ba returns for `bytes`
  ReconstructionError error;       // of `decoded` against the input
  int components = 0;
  double coefficient_step_mm = 0.0;
  bool bound_met = true;
  CodecV1Sizes sizes;
  double seconds = 0.0;
  int trials = 0;                  // quantisation settings tried
};

Expected<CodecV1Result> encode_v1(const Animation& animation, const CodecV1Params& params = {},
                                  const ProgressFn& progress = {});

// Decodes a v1 file held in memory; `path` names it in errors.
Expected<CompressedAnimation> decode_v1(const std::string& bytes, const std::string& path);

// True when `bytes` starts with v1's magic.
bool is_v1(const std::string& bytes);

}  // namespace meshreel
