// The cohesion sub-model registry (contact/cohesion_registry.hpp): every listed model is a valid case value and
// nothing else is; a value without a registry entry is an error naming the key and the allowed values, at case
// loading and at simulation setup, never a silent run without cohesion.
#include <catch2/catch.hpp>

#include <string>
#include <type_traits>

#include "solver/case/case_file.hpp"
#include "solver/contact/cohesion_registry.hpp"
#include "solver/core/errors.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;

TEST_CASE("cohesion registry: names round-trip, unknown values are refused with the allowed ones",
          "[contact][registry]") {
  for (const auto& name : contact::model_names(contact::CohesionModels{})) {
    const auto id = contact::parse_model<CohesionModel>("contact.cohesion_model", name, contact::CohesionModels{});
    CHECK(std::string(to_string(id)) == name);
  }
  for (const auto& name : contact::model_names(contact::BridgeModels{})) {
    const auto id = contact::parse_model<CapillaryModel>("contact.capillary_model", name, contact::BridgeModels{});
    CHECK(std::string(to_string(id)) == name);
  }
  CHECK_THROWS_WITH(contact::parse_model<CohesionModel>("contact.cohesion_model", "jkr", contact::CohesionModels{}),
                    Catch::Contains("contact.cohesion_model = \"jkr\"") && Catch::Contains("\"sjkr2\""));

  const std::string small = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
  CHECK_THROWS_AS(load_case(small, {"contact.cohesion_model=jkr"}), ConfigError);
  CHECK_THROWS_WITH(load_case(small, {"contact.cohesion_model=jkr"}),
                    Catch::Contains("contact.cohesion_model") && Catch::Contains("\"sjkr\""));
  CHECK(load_case(small, {"contact.cohesion_model=sjkr2"}).contact.cohesion_model == CohesionModel::kSjkr2);
}

TEST_CASE("a model value without a registry entry stops the simulation setup", "[contact][registry]") {
  test::Material m;
  auto setup = test::free_space(m, 1e-6, 0.1);
  Particles p;
  p.add(0, Vec3::Zero(), 0.002, 2500);
  setup.cohesion = static_cast<CohesionModel>(99);  // a value outside the registry
  CHECK_THROWS_AS(Simulation(setup, p), ConfigError);
  CHECK_THROWS_WITH(Simulation(setup, p), Catch::Contains("contact.cohesion_model") && Catch::Contains("\"none\""));
  setup.cohesion = CohesionModel::kSjkr;
  setup.capillary.model = static_cast<CapillaryModel>(7);
  CHECK_THROWS_WITH(Simulation(setup, p), Catch::Contains("contact.capillary_model") && Catch::Contains("\"willett\""));
  setup.capillary.model = CapillaryModel::kNone;
  CHECK_NOTHROW(Simulation(setup, p));
}

namespace {
/// For every model M of `list`: its value is its position, the name parses to it, and visit_model reaches M.
template <class Id, class... M>
void check_positions(const char* key, contact::ModelList<Id, M...> list) {
  int position = 0;
  auto one = [&](auto model) {
    using Model = decltype(model);
    const Id id = contact::model_id<Model>(list);
    CHECK(static_cast<int>(id) == position);
    CHECK(contact::parse_model<Id>(key, Model::kName, list) == id);
    bool visited = false;
    contact::visit_model(key, id, [&](auto m) { visited = std::is_same_v<decltype(m), Model>; }, list);
    CHECK(visited);
    ++position;
  };
  (one(M{}), ...);
}
}  // namespace

TEST_CASE("a registry model's value is its position: a model needs its entry and nothing else", "[contact][registry]") {
  check_positions("contact.cohesion_model", contact::CohesionModels{});
  check_positions("contact.capillary_model", contact::BridgeModels{});
}
