#pragma once
// The diagnosis's names for the parameter registry, which lives in the
// experiment layer (metering/experiment/Parameters.hpp, ParameterName.hpp)
// since the experiments' `--set NAME=VALUE` uses it too: the model a
// diagnosis varies (Model) and its parameters addressed by name. The
// diagnosis depends on the experiments, never the other way round.
#include "metering/experiment/Parameters.hpp"

namespace seeddem::metering::diagnosis {

using experiment::addressedPairs;
using experiment::apply;
using experiment::choice;
using experiment::isSeedMaterial;
using experiment::loadModel;
using experiment::Model;
using experiment::Parameter;
using experiment::paramsText;
using experiment::parseParameter;
using experiment::Target;
using experiment::value;

}  // namespace seeddem::metering::diagnosis
