#pragma once
/// @file
/// The --family flag of `tune` and `compare`: "all" or a comma-separated list of families.

#include <string>
#include <vector>

#include "cli_flags.h"
#include "command.h"
#include "derivlab/estimator/differentiator.h"

namespace derivlab::cli {

/// The families of `text` ("all": the five, in the library's order); UsageError naming `flag`
/// and the item for an unknown family or a repeated one.
inline std::vector<estimator::Family> ParseFamilies(const std::string& flag,
                                                    const std::string& text) {
  using estimator::Family;
  if (text == "all") {
    return {Family::kLeastSquares, Family::kJacobi, Family::kKalman, Family::kLevant,
            Family::kButterworth};
  }
  std::vector<Family> out;
  for (const std::string& item : flags::ParseList(flag, text)) {
    const auto f = estimator::ParseFamily(item);
    if (!f) {
      throw UsageError(flag + " " + text + ": '" + item +
                       "' is not all, ls, jacobi, kalman, levant or butterworth");
    }
    for (Family g : out) {
      if (g == *f) throw UsageError(flag + " " + text + ": '" + item + "' is listed twice");
    }
    out.push_back(*f);
  }
  return out;
}

}  // namespace derivlab::cli
