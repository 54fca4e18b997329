#pragma once
/// The registry of cohesion sub-models (cohesion_model.hpp): one line per model. A model listed here is a valid
/// value of its case key, is compiled into the pair loop, and is named in the errors for unknown values; a value
/// missing here is rejected at setup.
#include <string>
#include <type_traits>
#include <vector>

#include "solver/contact/cohesion_capillary.hpp"
#include "solver/contact/cohesion_consolidation.hpp"
#include "solver/contact/cohesion_luding.hpp"
#include "solver/contact/cohesion_model.hpp"
#include "solver/contact/cohesion_sjkr.hpp"
#include "solver/core/errors.hpp"

namespace dd::contact {

/// A registry: the models of one case key in order. A model's value of type Id (CohesionModel, CapillaryModel)
/// is its position in the list, so adding a model is adding its header and its entry here.
template <class Id, class... M>
struct ModelList {};

/// contact.cohesion_model
using CohesionModels =
    ModelList<CohesionModel, NoCohesion, SjkrCohesion, Sjkr2Cohesion, LudingCohesion, SjkrConsolidationCohesion>;
/// contact.capillary_model
using BridgeModels = ModelList<CapillaryModel, NoBridge, WillettBridge>;

/// The value of model M in registry `list`: its position (a compile error if M is not listed).
template <class M, class Id, class... L>
constexpr Id model_id(ModelList<Id, L...>) {
  constexpr bool same[] = {std::is_same_v<M, L>...};
  static_assert((std::is_same_v<M, L> || ...), "model_id: the model is not in this registry");
  int i = 0;
  while (!same[i]) ++i;
  return static_cast<Id>(i);
}

// The shorthand names of the built-in models are their positions.
static_assert(model_id<NoCohesion>(CohesionModels{}) == CohesionModel::kNone);
static_assert(model_id<SjkrCohesion>(CohesionModels{}) == CohesionModel::kSjkr);
static_assert(model_id<Sjkr2Cohesion>(CohesionModels{}) == CohesionModel::kSjkr2);
static_assert(model_id<LudingCohesion>(CohesionModels{}) == CohesionModel::kLuding);
static_assert(model_id<SjkrConsolidationCohesion>(CohesionModels{}) == CohesionModel::kSjkrConsolidation);
static_assert(model_id<NoBridge>(BridgeModels{}) == CapillaryModel::kNone);
static_assert(model_id<WillettBridge>(BridgeModels{}) == CapillaryModel::kWillett);

/// The case-file names of a registry's models, in registry order.
template <class Id, class... M>
std::vector<std::string> model_names(ModelList<Id, M...>) {
  return {M::kName...};
}

/// "\"none\", \"sjkr\", ..." for error messages.
template <class List>
std::string model_name_list(List list) {
  std::string s;
  for (const auto& n : model_names(list)) s += (s.empty() ? "\"" : ", \"") + n + "\"";
  return s;
}

/// The value of the model named `name` in registry `list`; ConfigError naming `key` and the allowed values
/// otherwise.
template <class Id, class... M>
Id parse_model(const std::string& key, const std::string& name, ModelList<Id, M...> list) {
  const char* names[] = {M::kName...};
  for (std::size_t i = 0; i < sizeof...(M); ++i)
    if (name == names[i]) return static_cast<Id>(i);
  throw ConfigError(key + " = \"" + name + "\" is not a known model; allowed: " + model_name_list(list));
}

/// The name of model `id` in registry `list` (nullptr if none has it).
template <class Id, class... M>
const char* model_name(Id id, ModelList<Id, M...>) {
  const char* names[] = {M::kName...};
  const int i = static_cast<int>(id);
  return i >= 0 && i < static_cast<int>(sizeof...(M)) ? names[i] : nullptr;
}

/// Calls f(M{}) for the model M of registry `list` whose value is `id`; ConfigError naming `key` and the allowed
/// values if none is (a value outside the registry).
template <class Id, class F, class... M>
void visit_model(const char* key, Id id, F&& f, ModelList<Id, M...> list) {
  int i = 0;
  const bool found = ((static_cast<int>(id) == i++ ? (f(M{}), true) : false) || ...);
  if (!found)
    throw ConfigError(std::string(key) + ": model value " + std::to_string(static_cast<int>(id)) +
                      " has no entry in the registry (contact/cohesion_registry.hpp); allowed: " +
                      model_name_list(list));
}

}  // namespace dd::contact
