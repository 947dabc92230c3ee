#pragma once
// The planner uses the project's one road reference line (include/iaplan/common/reference_line.hpp) under the
// names it was written with.

#include "iaplan/common/reference_line.hpp"

namespace iaplan::plan {

using WorldPoint = iaplan::Point2;
using FrenetPoint = iaplan::Frenet;
using ReferenceLinePoint = iaplan::ReferenceLinePoint;
using ReferenceLine = iaplan::ReferenceLine;

}  // namespace iaplan::plan
