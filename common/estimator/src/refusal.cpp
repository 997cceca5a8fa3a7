#include "derivlab/estimator/refusal.h"

namespace derivlab::estimator {

const char* ToString(Refusal r) {
  switch (r) {
    case Refusal::kNone: return "none";
    case Refusal::kNonFinite: return "non-finite";
    case Refusal::kDuplicate: return "duplicate";
    case Refusal::kOutOfOrder: return "out of order";
    case Refusal::kNoChannel: return "no such channel";
  }
  return "?";
}

}  // namespace derivlab::estimator
