#pragma once
// The verification table (verify.h): a VerifyResult as plain text or as Markdown, one line per
// check (name, items checked, failures, worst error, threshold), then the failure examples and a
// summary line.
#include <string>

#include "render/verify/verify_result.h"

namespace rdpn {

/// The table as plain text (one line per check, then the failure examples).
std::string format_verify_table(const VerifyResult& result);
/// The table as Markdown.
std::string format_verify_markdown(const VerifyResult& result);

}  // namespace rdpn
