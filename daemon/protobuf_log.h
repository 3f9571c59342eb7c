// libprotobuf's complaints folded: it logs an ERROR line for every message
// it refuses (e.g. a request whose string is not UTF-8), so anyone who
// reaches the control socket could flood the journal. The first few are
// logged as they come; after that one line a minute says how many more
// there were. Fatal ones always pass.
#pragma once

namespace articula::daemon {

// Installs the handler for the whole process (call once, from main).
void FoldProtobufLog();

}  // namespace articula::daemon
