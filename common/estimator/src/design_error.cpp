#include "derivlab/estimator/design_error.h"

#include <utility>

namespace derivlab::estimator {
namespace {
std::string NameOf(const DesignError::Namer& name, const std::string& field) {
  return name ? name(field) : field;
}
}  // namespace

DesignError::DesignError(std::string field, std::string value, std::string problem,
                         std::string other, std::string other_value)
    : std::invalid_argument(field + " " + value + " " + problem +
                            (other.empty() ? "" : " " + other + " " + other_value)),
      field_(std::move(field)),
      value_(std::move(value)),
      problem_(std::move(problem)),
      other_(std::move(other)),
      other_value_(std::move(other_value)) {}

std::string DesignError::Problem(const Namer& name) const {
  if (other_.empty()) return problem_;
  return problem_ + " " + NameOf(name, other_) + " " + other_value_;
}

std::string DesignError::Message(const Namer& name) const {
  return NameOf(name, field_) + " " + value_ + " " + Problem(name);
}

}  // namespace derivlab::estimator
