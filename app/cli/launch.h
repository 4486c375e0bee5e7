// mrta train --nproc N: one machine's ranks of a data-parallel run, started by mrta
// itself (docs/training.md#many-machines).
#pragma once

namespace mrta::cli {

/// True in a process that LaunchLocalRanks started (its --nproc is then ignored).
bool LaunchedRank();

/// Runs this process's own command line as `nproc` ranks on this machine (RANK,
/// WORLD_SIZE, LOCAL_WORLD_SIZE, MASTER_ADDR=127.0.0.1 and a free MASTER_PORT unless one
/// is set), forwards SIGINT and SIGTERM to them, waits for every one and says which
/// ended abnormally; after a failure the others have 10 s to end on their own before they
/// are killed. Returns the exit code: 0 when all succeeded, else the first failure's.
int LaunchLocalRanks(int nproc);

}  // namespace mrta::cli
