#pragma once
// The build's name, "metarl <version> (commit <sha>)": what --version prints and what each run
// records in provenance.json (the generated header is rewritten only when the commit changes).
#include <string>

#include "metarl_version.h"  // generated: METARL_VERSION, METARL_GIT_COMMIT

namespace metarl {
inline std::string build_identity() {
  return std::string("metarl ") + METARL_VERSION + " (commit " + METARL_GIT_COMMIT + ")";
}
}  // namespace metarl
