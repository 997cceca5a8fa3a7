#include "derivlab/dashboard/variant_json.h"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace derivlab::dashboard {
namespace {

using nlohmann::json;

[[noreturn]] void Bad(const std::string& field, const json& value, const std::string& problem) {
  throw std::invalid_argument("field \"" + field + "\": " + value.dump() + " " + problem);
}

std::string String(const std::string& field, const json& v) {
  if (!v.is_string()) Bad(field, v, "is not a string");
  return v.get<std::string>();
}

int Integer(const std::string& field, const json& v) {
  if (v.is_number_integer()) {
    const auto i = v.get<long long>();
    if (i < -1000 || i > 1000) Bad(field, v, "is out of range");
    return static_cast<int>(i);
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (d == std::floor(d) && std::abs(d) <= 1000) return static_cast<int>(d);
  }
  Bad(field, v, "is not an integer");
}

double Number(const std::string& field, const json& v) {
  if (!v.is_number()) Bad(field, v, "is not a number");
  return v.get<double>();
}

bool Flag(const std::string& field, const json& v) {
  if (!v.is_boolean()) Bad(field, v, "is not true or false");
  return v.get<bool>();
}

}  // namespace

lab::VariantRequest ParseVariantRequest(const std::string& body) {
  json j;
  try {
    j = json::parse(body);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(std::string("the body is not JSON: ") + e.what());
  }
  if (!j.is_object()) throw std::invalid_argument("the body is not a JSON object");
  lab::VariantRequest r;
  bool add = false, remove = false;
  for (const auto& [key, v] : j.items()) {
    if (v.is_null()) continue;  // an empty form field: keep
    if (key == "id") r.id = String(key, v);
    else if (key == "estimator") r.estimator = String(key, v);
    else if (key == "channel") r.channel = String(key, v);
    else if (key == "at") r.at = String(key, v);
    else if (key == "family") r.family = String(key, v);
    else if (key == "deriv") r.deriv = Integer(key, v);
    else if (key == "order") r.order = Integer(key, v);
    else if (key == "window_s") r.window_s = Number(key, v);
    else if (key == "alpha") r.alpha = Number(key, v);
    else if (key == "beta") r.beta = Number(key, v);
    else if (key == "chain_order") r.chain_order = Integer(key, v);
    else if (key == "q") r.q = Number(key, v);
    else if (key == "r_var") r.r_var = Number(key, v);
    else if (key == "levant_order") r.levant_order = Integer(key, v);
    else if (key == "lipschitz") r.lipschitz = Number(key, v);
    else if (key == "filter_order") r.filter_order = Integer(key, v);
    else if (key == "cutoff_hz") r.cutoff_hz = Number(key, v);
    else if (key == "add") add = Flag(key, v);
    else if (key == "remove") remove = Flag(key, v);
    else throw std::invalid_argument("unknown field \"" + key + "\"");
  }
  if (add && remove) throw std::invalid_argument("field \"remove\": true together with \"add\": true");
  r.action = add      ? lab::VariantRequest::Action::kAdd
             : remove ? lab::VariantRequest::Action::kRemove
                      : lab::VariantRequest::Action::kChange;
  lab::ValidateVariantRequest(r);
  return r;
}

}  // namespace derivlab::dashboard
