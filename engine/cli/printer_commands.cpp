// `countershade printers` and `countershade print`: the CLI face of the printer/ spooler.
#include <cstdio>

#include "engine/cli/commands.h"

namespace countershade::cli {

int run_printers(Args args) {
  (void)args;
  std::fprintf(stderr, "countershade printers: the spooler is being built\n");
  return 1;
}

int run_print(Args args) {
  (void)args;
  std::fprintf(stderr, "countershade print: the spooler is being built\n");
  return 1;
}

}  // namespace countershade::cli
