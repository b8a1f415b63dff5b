#pragma once
// The integrators of a ray segment (docs/design.md, "Integration"), and
// their names as the command line, the Python module and the VTK mapper
// take them.
#include <optional>
#include <span>
#include <string_view>

namespace tetcast {

// `paper`: the paper's formulas (colour and opacity linear in depth);
// `exact`: emission-absorption, exact for a scalar linear along the ray.
enum class Integrator { paper, exact };

const char* integrator_name(Integrator integrator);  // "paper", "exact"
// The integrator of that name; none for an unknown name.
std::optional<Integrator> parse_integrator(std::string_view name);
// Every integrator's name, for help texts and checks.
std::span<const char* const> integrator_names();

}  // namespace tetcast
