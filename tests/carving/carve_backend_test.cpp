// The shared backend test body, run against gold, cpu and (when built in) egl.
#include "tests/carving/carve_backend_suite.hpp"

namespace hullcap::testing {

std::string backend_name(const ::testing::TestParamInfo<CarveBackend>& param) {
  return to_string(param.param);
}

#if defined(HULLCAP_HAVE_EGL)
INSTANTIATE_TEST_SUITE_P(AllBackends, CarveBackendTest,
                         ::testing::Values(CarveBackend::kGold, CarveBackend::kCpu,
                                           CarveBackend::kEgl),
                         backend_name);
#else
INSTANTIATE_TEST_SUITE_P(AllBackends, CarveBackendTest,
                         ::testing::Values(CarveBackend::kGold, CarveBackend::kCpu), backend_name);
#endif

}  // namespace hullcap::testing
