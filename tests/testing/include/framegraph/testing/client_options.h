#pragma once

// The ClientOptions every DDS test starts from: the test's claimed domain, defaults otherwise.

#include "framegraph/client/client.h"
#include "framegraph/testing/test_domain.h"

namespace framegraph::testing {

/// A client of this test's claimed domain (framegraph::testing::TestDomain()).
inline client::ClientOptions Options() {
  client::ClientOptions o;
  o.domain_id = TestDomain();
  return o;
}

}  // namespace framegraph::testing
