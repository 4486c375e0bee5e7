// mrta: generate scenarios, evaluate and replay policies, benchmark the simulator.
#include <cstdio>
#include <exception>
#include <new>

#include "cli/commands.h"
#include "cli_options.h"
#include "mrta/infer/blas.h"

int main(int argc, char** argv) {
  mrta::infer::SingleThreadedBlas();  // every command: the same products as the trainer's
  CLI::App app{"mrta: multi-robot task allocation (CAM paper) simulator and tools"};
  app.require_subcommand(1);
  mrta::cli::RegisterGen(app);
  mrta::cli::RegisterEval(app);
  mrta::cli::RegisterReplay(app);
  mrta::cli::RegisterModel(app);
  mrta::cli::RegisterBench(app);
  mrta::cli::RegisterTrain(app);
  mrta::cli::RegisterReport(app);
  mrta::cli::RegisterShare(app);
  mrta::cli::RegisterExportWeb(app);
  mrta::app::StrictNumbers(app);  // after every option: integers and reals read strictly
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "mrta: error: %s (see --help)\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    // The commands estimate what they need before the large allocations; this is the rest.
    std::fprintf(stderr, "mrta: error: out of memory (a request for memory failed; try fewer tasks or scenarios)\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mrta: error: %s\n", e.what());
    return 1;
  }
  return mrta::cli::ExitCode();
}
