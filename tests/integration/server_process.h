#pragma once

// Moved to tests/testing/ (framegraph::testing), where framegraph-load shares it; this forward
// keeps the integration tests' and the service benchmark's include working.
#include "framegraph/testing/server_process.h"
