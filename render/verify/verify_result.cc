// The verification result's totals (verify_result.h).
#include "render/verify/verify_result.h"

namespace rdpn {

bool VerifyResult::passed() const {
  return failures() == 0;
}

int64_t VerifyResult::failures() const {
  int64_t total = 0;
  for (const CheckRow& row : rows) total += row.failures;
  return total;
}

}  // namespace rdpn
