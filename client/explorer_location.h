// Where farm-client finds the explorer page when --page is not given: at a
// fixed place relative to its own program, the same in the build tree (where
// the build links it to client/explorer/) and under an installed prefix
// (bin/farm-client and share/volfarm/explorer/), so that an installed
// farm-client never refers to the source tree.
#pragma once

#include <string>

namespace client {

std::string defaultExplorerDir();

}  // namespace client
