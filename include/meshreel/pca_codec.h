// The thesis PCA codec for vertex animations (trajectory PCA, Alexa & Mueller 2000 in the form of Vasa &
// Skala 2007). D is the 3F x V matrix of frames (rows x0, y0, z0, x1, ...: one column per vertex
// trajectory), m its row means (the mean trajectory: each frame's centroid), S = D - m. The n eigenvectors
// of S*S^T with the largest eigenvalues form EVn (3F x n); C = EVn^T * S (n x V, the control
// trajectories). Decoding: D ~ EVn * C + m.
#pragma once

#include <vector>

#include "meshreel/animation.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"
#include "meshreel/types.h"

namespace meshreel {

// What a .3ba file holds besides the topology: enough to decode every frame.
struct PcaBasis {
  VectorXf mean;     // 3F: mean trajectory m
  MatrixXfR basis;   // 3F x n: EVn
  MatrixXfR coeffs;  // n x V: C
  int64_t num_frames() const { return mean.size() / 3; }
  int64_t num_vertices() const { return coeffs.cols(); }
  int64_t num_components() const { return basis.cols(); }
};

// Errors of a reconstruction against the original, in millimetres. KG error after Karni & Gotsman 2004:
// 100 * ||A - A~|| / ||A - E(A)||, E(A) each frame's centroid (Frobenius norms over all frames).
struct ReconstructionError {
  double kg_percent = 0.0;
  double rms_mm = 0.0;                    // over all vertices of all frames (vertex error = 3D distance)
  double max_mm = 0.0;                    // largest vertex error over all frames
  std::vector<float> max_mm_per_frame;    // F
  std::vector<float> rms_mm_per_frame;    // F
};

struct PcaParams {
  int components = 0;           // n; 0: the smallest n meeting max_error_mm or kg_percent
  double max_error_mm = 0.0;    // bound on the largest vertex error over all frames (0: unused)
  double kg_percent = 0.0;      // bound on the KG error (0: unused)
  int max_components = 0;       // search limit; 0: min(3F, V)
  // Above this size of the smaller Gram matrix, a randomized truncated SVD (Halko et al. 2011) of rank
  // max(components, randomized_rank) replaces the full eigendecomposition.
  int max_gram_size = 2400;
  int randomized_rank = 160;
  // Subspace iterations of the randomized SVD, each two passes over S: 1 finds the same component counts as
  // 2 on the 1,000-frame bench (docs/benchmarks.md) for a fifth less time; the bound is checked either way.
  int randomized_power_iterations = 1;
};

struct PcaResult {
  PcaBasis pca;
  std::vector<double> eigenvalues;   // of S*S^T, descending (as many as were computed)
  ReconstructionError error;         // of the float decode
  bool bound_met = true;             // false when max_components could not meet the bound
  bool randomized = false;
  double seconds = 0.0;
};

// The 3F x V matrix D of an animation (see above).
MatrixXfR trajectory_matrix(const Animation& animation);

// Decomposes and truncates. Errors: empty animation, frames of different sizes, a bound that is not positive.
Expected<PcaResult> pca_compress(const Animation& animation, const PcaParams& params = {},
                                 const ProgressFn& progress = {});

// The same, on a ready trajectory matrix D (3F x V).
Expected<PcaResult> pca_compress_matrix(const MatrixXfR& D, const PcaParams& params = {},
                                        const ProgressFn& progress = {});

// The smallest n <= pca.num_components() for which the first n components reproduce D (3F x V) within
// max_error_mm at every vertex of every frame; -1 when all of them do not.
int64_t components_for_max_error(const MatrixXfR& D, const PcaBasis& pca, double max_error_mm);

// EVn * C + m (3F x V).
MatrixXfR pca_reconstruct(const PcaBasis& pca);

// Errors of `approx` (3F x V) against `D` (3F x V).
ReconstructionError reconstruction_error(const MatrixXfR& D, const MatrixXfR& approx);
// Errors of the decode EVn * C + m against `D` (3F x V), a few frames at a time: without pca_reconstruct's
// 3F x V temporary.
ReconstructionError reconstruction_error(const MatrixXfR& D, const PcaBasis& pca);

// Frame f of a 3F x V matrix as #V x 3 positions.
MatrixX3f frame_of(const MatrixXfR& D, int64_t f);

}  // namespace meshreel
