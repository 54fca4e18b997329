#pragma once
/// The registry of cohesion sub-models (cohesion_model.hpp): one line per model. A model listed here is a valid
/// value of its case key, is compiled into the pair loop, and is named in the errors for unknown values; a value
/// missing here is rejected at setup.
#include <string>
#include <vector>

#include "solver/contact/cohesion_capillary.hpp"
#include "solver/contact/cohesion_luding.hpp"
#include "solver/contact/cohesion_model.hpp"
#include "solver/contact/cohesion_sjkr.hpp"
#include "solver/core/errors.hpp"

namespace dd::contact {

template <class... M>
struct ModelList {};

/// contact.cohesion_model
using CohesionModels = ModelList<NoCohesion, SjkrCohesion, Sjkr2Cohesion, LudingCohesion>;
/// contact.capillary_model
using BridgeModels = ModelList<NoBridge, WillettBridge>;

/// The case-file names of a registry's models, in registry order.
template <class... M>
std::vector<std::string> model_names(ModelList<M...>) {
  return {M::kName...};
}

/// "\"none\", \"sjkr\", ..." for error messages.
template <class List>
std::string model_name_list(List list) {
  std::string s;
  for (const auto& n : model_names(list)) s += (s.empty() ? "\"" : ", \"") + n + "\"";
  return s;
}

/// The id of the model named `name` in registry `list`; ConfigError naming `key` and the allowed values otherwise.
template <class Id, class... M>
Id parse_model(const std::string& key, const std::string& name, ModelList<M...> list) {
  Id id{};
  const bool found = ((name == M::kName ? (id = M::kId, true) : false) || ...);
  if (!found) throw ConfigError(key + " = \"" + name + "\" is not a known model; allowed: " + model_name_list(list));
  return id;
}

/// The name of model `id` in registry `list` (nullptr if none has it).
template <class Id, class... M>
const char* model_name(Id id, ModelList<M...>) {
  const char* name = nullptr;
  ((id == M::kId ? (name = M::kName, true) : false) || ...);
  return name;
}

/// Calls f(M{}) for the model M of registry `list` whose id is `id`; ConfigError naming `key` and the allowed
/// values if none is (an enum value added without its registry line).
template <class Id, class F, class... M>
void visit_model(const char* key, Id id, F&& f, ModelList<M...> list) {
  const bool found = ((id == M::kId ? (f(M{}), true) : false) || ...);
  if (!found)
    throw ConfigError(std::string(key) + ": model value " + std::to_string(static_cast<int>(id)) +
                      " has no entry in the registry (contact/cohesion_registry.hpp); allowed: " +
                      model_name_list(list));
}

}  // namespace dd::contact
