#include "runtime/core/error.hpp"

namespace hullcap {

void throw_contract_error(const char* file, int line, const char* expr,
                          const std::string& message) {
  throw ContractError(fmt::format("{}:{}: check '{}' failed{}{}", file, line, expr,
                                  message.empty() ? "" : ": ", message));
}

}  // namespace hullcap
