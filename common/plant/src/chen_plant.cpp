#include "derivlab/plant/chen_plant.h"

namespace derivlab::plant {

ChenPlant::ChenPlant(const ChenParams& params) : stepper_(params), sample_(stepper_.Current()) {}

void ChenPlant::AdvanceTo(double t_s) {
  if (t_s > stepper_.t_s()) sample_ = stepper_.AdvanceTo(t_s);
}

void ChenPlant::Truth(std::span<TruthValue> out) const {
  const ChenState x{sample_.x1, sample_.x2, sample_.x3};
  const ChenState dx = ChenRhs(stepper_.params(), x);  // eq. (35)
  out[0].count = 4;
  for (int j = 0; j <= kChenMaxDeriv; ++j) out[0].d[j] = sample_.Derivative(j);
  out[1].count = 2;
  out[1].d[0] = x[1];
  out[1].d[1] = dx[1];
  out[2].count = 2;
  out[2].d[0] = x[2];
  out[2].d[1] = dx[2];
}

}  // namespace derivlab::plant
