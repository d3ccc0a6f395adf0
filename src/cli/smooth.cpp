#include <cstdio>

#include "args.h"
#include "commands.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/laplacian_smooth.h"
#include "registration_common.h"

namespace meshreel::cli {

namespace {
constexpr const char* kHelp = R"(usage: meshreel smooth IN OUT --iterations N [--lambda L] [--taubin MU] [--cotangent] [--units U]

Laplacian smoothing of a mesh, keeping its vertex order, polygons and UVs (OBJ in, OBJ out: only positions change).
  --iterations N   smoothing steps (default 10)
  --lambda L       step towards the neighbour average (default 0.5)
  --taubin MU      add Taubin's inflating step MU after each step (e.g. -0.53): no shrinking
  --cotangent      cotangent weights instead of uniform
)";
}  // namespace

int cmd_smooth(const Argv& argv) {
  Args args(argv, {"iterations", "lambda", "taubin", "units"}, {"help", "cotangent"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 2) throw UsageError("needs IN and OUT (see --help)");
  ReadMeshParams rp;
  rp.units = unit_option(args, "units");
  auto in = read_mesh(args.positional()[0], rp);
  if (!in) throw UsageError(in.error().message);
  LaplacianSmoothParams p;
  p.iterations = args.get_int("iterations", p.iterations);
  p.lambda = args.get_double("lambda", p.lambda);
  p.taubin_mu = args.get_double("taubin", 0.0);
  p.cotangent = args.flag("cotangent");
  if (p.iterations < 0) throw UsageError("--iterations must be >= 0");
  const MatrixX3f V = laplacian_smooth(in->mesh.V, in->mesh.F, p);
  if (Status st = write_like_source(args.positional()[1], args.positional()[0], *in, V); !st) throw UsageError(st.error().message);
  std::printf("%s -> %s: %d %s iterations (lambda %.3g%s)\n", args.positional()[0].c_str(), args.positional()[1].c_str(),
              p.iterations, p.cotangent ? "cotangent" : "uniform", p.lambda, p.taubin_mu != 0 ? ", Taubin" : "");
  return 0;
}

}  // namespace meshreel::cli
