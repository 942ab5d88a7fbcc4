// chaindyn/api/http/http.hpp — the one place that includes cpp-httplib.
//
// Include order: Eigen (core/types.hpp) before <httplib.h>. httplib pulls in <resolv.h>,
// which defines a macro `_res` that breaks Eigen's templates when Eigen comes second.
// Every file of api/, server/, tests/ and fuzz/ that needs httplib includes this header
// instead of <httplib.h>.
#pragma once

#include "core/types.hpp"

#include <httplib.h>
